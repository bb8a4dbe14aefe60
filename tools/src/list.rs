//! `lvfmu list [--json]`: the registry of FMUs (`lv_fmus::FMUS`) for the shell scripts and the
//! Python tests, which read it instead of keeping their own lists of identifiers.

use serde_json::{json, Value};

/// One object per FMU, in build order:
/// `{"id": "lv_pd", "package": "lv-pd-fmu", "role": "autopilot", "autopilot": "pd"}`
/// (`"autopilot": null` for the plant).
pub fn json() -> Value {
    Value::Array(
        lv_fmus::FMUS
            .iter()
            .map(|f| {
                json!({
                    "id": f.id,
                    "package": f.package,
                    "role": f.role.name(),
                    "autopilot": f.role.autopilot().map(|k| k.name()),
                })
            })
            .collect(),
    )
}

/// One line per FMU, tab-separated: `id  package  role  autopilot-kind` (`-` for the plant).
pub fn text() -> String {
    lv_fmus::FMUS
        .iter()
        .map(|f| {
            format!("{}\t{}\t{}\t{}\n", f.id, f.package, f.role.name(), f.role.autopilot().map_or("-", |k| k.name()))
        })
        .collect()
}

/// Prints [`text`] or [`json`] on stdout.
pub fn print(as_json: bool) {
    if as_json {
        println!("{:#}", json());
    } else {
        print!("{}", text());
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn json_and_text_list_every_fmu() {
        let v = super::json();
        let a = v.as_array().map_or(0, Vec::len);
        assert_eq!(a, lv_fmus::FMUS.len());
        assert_eq!(super::text().lines().count(), lv_fmus::FMUS.len());
        assert_eq!(v[0]["id"], lv_fmus::FMUS[0].id);
    }
}
