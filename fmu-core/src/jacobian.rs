//! [`Jacobian`]: analytic partial derivatives of a model, by value reference (no physics).

/// Partial derivatives ∂unknown/∂known at one point: `unknowns` (outputs, state derivatives)
/// × `knowns` (continuous states, inputs), by value reference, dense and row-major. Entries not
/// set are 0.
#[derive(Debug, Clone, PartialEq)]
pub struct Jacobian {
    pub unknowns: Vec<u32>,
    pub knowns: Vec<u32>,
    /// `unknowns.len() × knowns.len()`, row-major.
    pub data: Vec<f64>,
}

impl Jacobian {
    /// All zero.
    pub fn new(unknowns: Vec<u32>, knowns: Vec<u32>) -> Self {
        let data = vec![0.0; unknowns.len() * knowns.len()];
        Jacobian { unknowns, knowns, data }
    }

    fn index(&self, unknown: u32, known: u32) -> Option<usize> {
        let r = self.unknowns.iter().position(|u| *u == unknown)?;
        let c = self.knowns.iter().position(|k| *k == known)?;
        Some(r * self.knowns.len() + c)
    }

    /// Sets ∂unknown/∂known; `false` (nothing set) when either is not in the lists.
    pub fn set(&mut self, unknown: u32, known: u32, value: f64) -> bool {
        match self.index(unknown, known).and_then(|i| self.data.get_mut(i)) {
            Some(x) => {
                *x = value;
                true
            }
            None => false,
        }
    }

    /// ∂unknown/∂known, `None` when either is not in the lists.
    pub fn get(&self, unknown: u32, known: u32) -> Option<f64> {
        self.index(unknown, known).and_then(|i| self.data.get(i)).copied()
    }

    /// The row of `unknown` (its partials w.r.t. every known, in `knowns` order).
    pub fn row(&self, unknown: u32) -> Option<&[f64]> {
        let r = self.unknowns.iter().position(|u| *u == unknown)?;
        let n = self.knowns.len();
        self.data.get(r * n..(r + 1) * n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_and_get_by_value_reference() {
        let mut j = Jacobian::new(vec![10, 11], vec![1, 2, 3]);
        assert!(j.set(11, 3, 2.5));
        assert!(!j.set(12, 3, 1.0) && !j.set(10, 4, 1.0));
        assert_eq!(j.get(11, 3), Some(2.5));
        assert_eq!(j.get(10, 1), Some(0.0));
        assert_eq!(j.row(11), Some(&[0.0, 0.0, 2.5][..]));
        assert_eq!(j.get(9, 1), None);
    }
}
