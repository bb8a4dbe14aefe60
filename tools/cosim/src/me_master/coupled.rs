//! The coupled system: plant + autopilot Model Exchange FMUs as one ODE (states stacked
//! `[plant states…, autopilot states…]`), its right-hand side from fmi2GetDerivatives and its
//! Jacobian from fmi2GetDirectionalDerivative and the connections (chain rule).

use anyhow::{bail, Result};
use lv_reference::guidance::Command;
use lv_reference::integrate::OdeSystem;
use lv_reference::sim::RunPoint;
use nalgebra::DMatrix;
use std::cell::{Cell, RefCell};

use super::fmu::MeFmu;

/// The plant outputs fed to the autopilot, by name (each connected to the autopilot input of
/// the same name when the autopilot has it); θc(t) goes to `theta_c`; `delta_c` back.
pub const PLANT_TO_AUTOPILOT: [&str; 3] = ["theta", "q", "delta"];

/// The value references of [`Coupled::assemble`]: the plant's unknowns (derivatives, then the
/// outputs the autopilot reads) and knowns (states, then `delta_c`), the autopilot's unknowns
/// (derivatives, then `delta_c`) and knowns (states, then its inputs from the plant).
struct JacVrs {
    pu: Vec<u32>,
    pk: Vec<u32>,
    au: Vec<u32>,
    ak: Vec<u32>,
}

/// Plant + autopilot + guidance as one [`OdeSystem`].
///
/// Every evaluation at (t, x) sets the time and both FMUs' states, then follows the connections
/// in their causal order (plant outputs → autopilot inputs with θc(t) → autopilot `delta_c` →
/// plant `delta_c`) and reads the derivatives. The FMUs keep the last (t, x) set (cached: a
/// Jacobian at the point of the last right-hand side costs no setter).
///
/// **Refused evaluations.** A stiff solver evaluates trial points that are not on the solution
/// (Newton iterates; with the paper's κ, |Δc| up to 1e308, and κ(y) overflowing beyond
/// |y| ≈ 1e21). Where an FMU refuses such a point (fmi2Error: a non-finite Δc, a non-finite
/// derivative) the right-hand side is returned as NaN — the reference engine's own value there —
/// and the solver rejects the trial step exactly as it does in the reference engine; the FMU is
/// brought back with fmi2SetFMUstate (the FMI 2.0 way after fmi2Error) to the state saved at
/// the start of continuous-time mode (its time, states and inputs are set again at the next
/// evaluation). Refusals are counted and the last one kept ([`Coupled::refusals`]); a failing
/// restore is fatal (the run stops with it).
pub struct Coupled<'a> {
    pub plant: &'a MeFmu,
    pub autopilot: &'a MeFmu,
    pub command: Command,
    /// Plant output vrs [`PLANT_TO_AUTOPILOT`] that the autopilot reads, and the autopilot input vrs.
    plant_out: Vec<u32>,
    ap_in: Vec<u32>,
    theta_c_in: Option<u32>,
    dc_out: u32,
    dc_in: u32,
    /// The plant's theta, q, delta (read at every accepted step: [`Coupled::observe`]).
    obs_vrs: [u32; 3],
    /// Jacobian from directional derivatives (both FMUs provide them) or finite differences.
    pub analytic: bool,
    /// The (t, x) the FMUs hold, if known (the buffer is reused: no allocation per point).
    cache: RefCell<(bool, f64, Vec<f64>)>,
    /// The unknowns and knowns of [`Coupled::assemble`] (fixed by the connections) and its
    /// column buffers (reused from Jacobian to Jacobian).
    jac_vrs: JacVrs,
    jac_cols: RefCell<(Vec<f64>, Vec<f64>)>,
    refused: Cell<usize>,
    last_refusal: RefCell<Option<String>>,
    fatal: RefCell<Option<String>>,
}

impl<'a> Coupled<'a> {
    /// Resolves the connections by name.
    pub fn new(plant: &'a MeFmu, autopilot: &'a MeFmu, command: Command) -> Result<Self> {
        let mut plant_out = Vec::new();
        let mut ap_in = Vec::new();
        for n in PLANT_TO_AUTOPILOT {
            if autopilot.has_input(n) {
                plant_out.push(plant.vr(n)?);
                ap_in.push(autopilot.vr(n)?);
            }
        }
        if ap_in.is_empty() {
            bail!("{}: none of the inputs {PLANT_TO_AUTOPILOT:?}: not an autopilot of this plant", autopilot.id);
        }
        let theta_c_in = if autopilot.has_input("theta_c") { Some(autopilot.vr("theta_c")?) } else { None };
        let (dc_out, dc_in) = (autopilot.vr("delta_c")?, plant.vr("delta_c")?);
        let jac_vrs = JacVrs {
            pu: plant.derivative_vrs.iter().chain(&plant_out).copied().collect(),
            pk: plant.state_vrs.iter().copied().chain([dc_in]).collect(),
            au: autopilot.derivative_vrs.iter().copied().chain([dc_out]).collect(),
            ak: autopilot.state_vrs.iter().chain(&ap_in).copied().collect(),
        };
        let (np, na, m) = (plant.n_states(), autopilot.n_states(), plant_out.len());
        let jac_cols = RefCell::new((vec![0.0; (np + m) * (np + 1)], vec![0.0; (na + 1) * (na + m)]));
        Ok(Coupled {
            plant,
            autopilot,
            command,
            plant_out,
            ap_in,
            theta_c_in,
            dc_out,
            dc_in,
            obs_vrs: [plant.vr("theta")?, plant.vr("q")?, plant.vr("delta")?],
            analytic: plant.provides_directional_derivative && autopilot.provides_directional_derivative,
            cache: RefCell::new((false, 0.0, Vec::with_capacity(np + na))),
            jac_vrs,
            jac_cols,
            refused: Cell::new(0),
            last_refusal: RefCell::new(None),
            fatal: RefCell::new(None),
        })
    }

    fn np(&self) -> usize {
        self.plant.n_states()
    }

    /// Refused evaluations so far, and the last refusal.
    pub fn refusals(&self) -> (usize, Option<String>) {
        (self.refused.get(), self.last_refusal.borrow().clone())
    }

    /// The error that made the system unusable (a failed restore), if any.
    pub fn fatal(&self) -> Option<String> {
        self.fatal.borrow().clone()
    }

    /// Sets (t, x) on both FMUs and closes the loop; returns the Δc now set on the plant.
    pub fn set_point(&self, t: f64, x: &[f64]) -> Result<f64> {
        if let Some(e) = self.fatal.borrow().as_ref() {
            bail!("{e}");
        }
        let np = self.np();
        for f in [self.plant, self.autopilot] {
            f.set_time(t)?;
        }
        self.plant.set_states(&x[..np])?;
        if self.autopilot.n_states() > 0 {
            self.autopilot.set_states(&x[np..])?;
        }
        let m = self.plant_out.len();
        let mut u = [0.0; PLANT_TO_AUTOPILOT.len() + 1];
        self.plant.get_reals(&self.plant_out, &mut u[..m])?;
        let mut vrs = [0u32; PLANT_TO_AUTOPILOT.len() + 1];
        vrs[..m].copy_from_slice(&self.ap_in);
        let n = match self.theta_c_in {
            Some(vr) => {
                (vrs[m], u[m]) = (vr, self.command.theta_c(t));
                m + 1
            }
            None => m,
        };
        self.autopilot.set_reals(&vrs[..n], &u[..n])?;
        let mut dc = [f64::NAN];
        self.autopilot.get_reals(&[self.dc_out], &mut dc)?;
        self.plant.set_reals(&[self.dc_in], &dc)?;
        Ok(dc[0])
    }

    /// The run's point at (t, x) for its extremes: Θ, Q, Δ as the plant outputs them there (Δ = Δc
    /// with τa = 0), θc(t), Θ̇c(t). Sets (t, x) unless the FMUs hold it already (after an accepted
    /// step they do: the solver evaluated the derivatives there).
    pub fn observe(&self, t: f64, x: &[f64]) -> Result<RunPoint> {
        self.ensure_point(t, x)?;
        let mut y = [0.0; 3];
        self.plant.get_reals(&self.obs_vrs, &mut y)?;
        let [theta, q, delta] = y;
        Ok(RunPoint { t, theta, q, delta, theta_c: self.command.theta_c(t), theta_c_dot: self.command.theta_c_dot(t) })
    }

    /// [`Coupled::set_point`] unless the FMUs hold (t, x) already.
    fn ensure_point(&self, t: f64, x: &[f64]) -> Result<()> {
        let hit = {
            let c = self.cache.borrow();
            c.0 && c.1 == t && c.2.as_slice() == x
        };
        if !hit {
            self.invalidate();
            self.set_point(t, x)?;
            let mut c = self.cache.borrow_mut();
            c.2.clear();
            c.2.extend_from_slice(x);
            (c.0, c.1) = (true, t);
        }
        Ok(())
    }

    /// Forgets the cached point (after anything that changed the FMUs behind the cache's back).
    pub fn invalidate(&self) {
        self.cache.borrow_mut().0 = false;
    }

    fn derivatives(&self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<()> {
        self.ensure_point(t, x)?;
        let np = self.np();
        self.plant.get_derivatives(&mut dx[..np])?;
        if self.autopilot.n_states() > 0 {
            self.autopilot.get_derivatives(&mut dx[np..])?;
        }
        Ok(())
    }

    /// A refused evaluation: count it, restore both FMUs.
    fn refusal(&self, e: anyhow::Error) {
        self.invalidate();
        if self.fatal.borrow().is_some() {
            return;
        }
        self.refused.set(self.refused.get() + 1);
        *self.last_refusal.borrow_mut() = Some(format!("{e:#}"));
        for f in [self.plant, self.autopilot] {
            if let Err(r) = f.restore_state() {
                *self.fatal.borrow_mut() = Some(format!("after a refused evaluation ({e:#}): {r:#}"));
                return;
            }
        }
    }

    /// The Jacobian of the stacked system from directional derivatives:
    ///
    /// ```text
    /// plant:     ẋp = fp(xp, Δc),  y = (theta, q, delta) = hp(xp)          (y independent of Δc: τa > 0)
    /// autopilot: ẋa = fa(xa, y, θc(t)),  Δc = ga(xa, y, θc(t))
    /// dΔc/dxp = ∂ga/∂y · ∂hp/∂xp,   dΔc/dxa = ∂ga/∂xa
    /// J = [ ∂fp/∂xp + ∂fp/∂Δc · dΔc/dxp    ∂fp/∂Δc · dΔc/dxa ]
    ///     [ ∂fa/∂y · ∂hp/∂xp                ∂fa/∂xa           ]
    /// ```
    ///
    /// One fmi2GetDirectionalDerivative per known: each plant state and `delta_c` (unknowns: the
    /// plant's derivatives and y), each autopilot state and connected input (unknowns: its
    /// derivatives and `delta_c`).
    fn assemble(&self, t: f64, x: &[f64], jac: &mut DMatrix<f64>) -> Result<()> {
        self.ensure_point(t, x)?;
        let (np, na, m) = (self.np(), self.autopilot.n_states(), self.plant_out.len());
        let JacVrs { pu, pk, au, ak } = &self.jac_vrs;
        let mut cols = self.jac_cols.borrow_mut();
        let (pflat, aflat) = &mut *cols;
        // Plant: columns [xp…, Δc] of [ders (np); y (m)].
        for (k, col) in pk.iter().zip(pflat.chunks_exact_mut(np + m)) {
            self.plant.directional_derivative(pu, &[*k], &[1.0], col)?;
        }
        // Autopilot: columns [xa…, inputs from the plant…] of [ders (na); Δc].
        for (k, col) in ak.iter().zip(aflat.chunks_exact_mut(na + 1)) {
            self.autopilot.directional_derivative(au, &[*k], &[1.0], col)?;
        }
        let pcol = |j: usize, i: usize| pflat[j * (np + m) + i];
        let acol = |j: usize, i: usize| aflat[j * (na + 1) + i];
        // ∂y/∂xp (m × np) and dΔc/dx (np + na).
        let dy = |i: usize, j: usize| pcol(j, np + i);
        let mut ddc = vec![0.0; np + na];
        for (j, d) in ddc.iter_mut().enumerate().take(np) {
            *d = (0..m).map(|i| acol(na + i, na) * dy(i, j)).sum();
        }
        for j in 0..na {
            ddc[np + j] = acol(j, na);
        }
        jac.fill(0.0);
        for r in 0..np {
            let b = pcol(np, r); // ∂ẋp_r/∂Δc
            for j in 0..np {
                jac[(r, j)] = pcol(j, r) + b * ddc[j];
            }
            for j in 0..na {
                jac[(r, np + j)] = b * ddc[np + j];
            }
        }
        for r in 0..na {
            for j in 0..np {
                jac[(np + r, j)] = (0..m).map(|i| acol(na + i, r) * dy(i, j)).sum();
            }
            for j in 0..na {
                jac[(np + r, np + j)] = acol(j, r);
            }
        }
        Ok(())
    }
}

impl OdeSystem for Coupled<'_> {
    fn dim(&self) -> usize {
        self.plant.n_states() + self.autopilot.n_states()
    }

    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        if let Err(e) = self.derivatives(t, x, dx) {
            self.refusal(e);
            dx.fill(f64::NAN);
        }
    }

    /// From directional derivatives ([`Coupled::assemble`]); NaN where an FMU refuses the point
    /// (as the reference's analytic Jacobian is non-finite there). Without directional
    /// derivatives: false (the solver's finite differences of [`OdeSystem::rhs`]).
    fn jacobian(&self, t: f64, x: &[f64], jac: &mut DMatrix<f64>) -> bool {
        if !self.analytic {
            return false;
        }
        if let Err(e) = self.assemble(t, x, jac) {
            self.refusal(e);
            jac.fill(f64::NAN);
        }
        true
    }
}
