//! `lvfmu list [--json]`: the registry of FMUs (`lv_fmus::FMUS`) for the shell scripts and the
//! Python tests, which read it instead of keeping their own lists of identifiers.

use lv_cosim::fmi_version::FmiVersion;
use serde_json::{json, Value};

/// One object per FMU, in build order:
/// `{"id": "lv_pd", "package": "lv-pd-fmu", "role": "autopilot", "autopilot": "pd",
///   "fmi_versions": ["2.0", "3.0"], "files": {"2.0": "target/fmu/lv_pd.fmu", "3.0": "target/fmu3/lv_pd.fmu"}}`
/// (`"autopilot": null` for the plant; `files`: where `lvfmu build` writes each version by default,
/// relative to the workspace root).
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
                    "fmi_versions": FmiVersion::ALL.map(FmiVersion::attribute),
                    "files": FmiVersion::ALL
                        .iter()
                        .map(|v| (v.attribute().to_string(), json!(format!("target/{}/{}.fmu", v.default_dir(), f.id))))
                        .collect::<serde_json::Map<String, Value>>(),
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
        let id = lv_fmus::FMUS[0].id;
        assert_eq!(v[0]["files"]["3.0"], format!("target/fmu3/{id}.fmu"));
        assert_eq!(v[0]["files"]["2.0"], format!("target/fmu/{id}.fmu"));
        assert_eq!(v[0]["fmi_versions"], serde_json::json!(["2.0", "3.0"]));
    }
}
