//! What the certificate's rows share: [`Requirement`] (one verdict), the number format of the
//! messages, NaN as the worst value, the markdown table.

use serde::Serialize;

/// One requirement and its verdict.
#[derive(Debug, Clone, Serialize)]
pub struct Requirement {
    /// `R1` … `R9`.
    pub id: &'static str,
    pub text: String,
    pub holds: bool,
    /// The worst value found (in `unit`) and where (run id and parameters).
    pub worst: f64,
    pub unit: &'static str,
    #[serde(rename = "where")]
    pub at: String,
    pub detail: String,
}

/// NaN counts as the worst value.
pub fn worse(x: f64) -> f64 {
    if x.is_nan() {
        f64::INFINITY
    } else {
        x
    }
}

/// A number for a message: fixed notation in [1e-3, 1e6), exponent notation outside.
pub fn num(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-3..1e6).contains(&x.abs()) {
        format!("{x:.6}")
    } else {
        format!("{x:.6e}")
    }
}

/// A markdown table.
pub fn table(s: &mut String, header: &[&str], rows: impl IntoIterator<Item = Vec<String>>) {
    let line = |cells: &[String]| {
        let cells: Vec<String> = cells.iter().map(|c| c.replace('|', "\\|")).collect();
        format!("| {} |\n", cells.join(" | "))
    };
    s.push_str(&line(&header.iter().map(|h| h.to_string()).collect::<Vec<_>>()));
    s.push_str(&line(&vec!["---".to_string(); header.len()]));
    for r in rows {
        s.push_str(&line(&r));
    }
}
