//! A parsed XML element tree (quick-xml), for the writers' structure tests.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;
use std::collections::BTreeMap;

#[derive(Debug)]
pub struct Node {
    pub name: String,
    pub attrs: BTreeMap<String, String>,
    /// Attribute names in document order.
    pub attr_order: Vec<String>,
    pub children: Vec<Node>,
}

impl Node {
    pub fn child(&self, name: &str) -> &Node {
        self.children.iter().find(|c| c.name == name).unwrap_or_else(|| panic!("<{}> has no <{name}>", self.name))
    }
    pub fn children_named<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Node> + 'a {
        self.children.iter().filter(move |c| c.name == name)
    }
    pub fn attr(&self, name: &str) -> Option<&str> {
        self.attrs.get(name).map(String::as_str)
    }
    pub fn names(&self) -> Vec<&str> {
        self.children.iter().map(|c| c.name.as_str()).collect()
    }
}

fn node(e: &BytesStart) -> Node {
    let mut attrs = BTreeMap::new();
    let mut attr_order = Vec::new();
    for a in e.attributes() {
        let a = a.unwrap();
        let k = AsRef::<str>::as_ref(&a.key).to_string();
        let v = a.normalized_value(quick_xml::XmlVersion::Implicit1_0).unwrap().into_owned();
        attr_order.push(k.clone());
        attrs.insert(k, v);
    }
    Node { name: AsRef::<str>::as_ref(&e.name()).to_string(), attrs, attr_order, children: vec![] }
}

/// The root element of `xml`.
pub fn parse(xml: &str) -> Node {
    let mut r = Reader::from_str(xml);
    let mut stack = vec![Node { name: "#doc".into(), attrs: BTreeMap::new(), attr_order: vec![], children: vec![] }];
    loop {
        match r.read_event().unwrap() {
            Event::Start(e) => stack.push(node(&e)),
            Event::Empty(e) => {
                let n = node(&e);
                stack.last_mut().unwrap().children.push(n);
            }
            Event::End(_) => {
                let n = stack.pop().unwrap();
                stack.last_mut().unwrap().children.push(n);
            }
            Event::Eof => break,
            _ => {}
        }
    }
    assert_eq!(stack.len(), 1, "unbalanced XML");
    let mut doc = stack.pop().unwrap();
    assert_eq!(doc.children.len(), 1);
    doc.children.pop().unwrap()
}
