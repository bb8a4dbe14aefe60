//! `lvfmu simulate --ssp FILE`: runs any SSP 1.0 system of FMI 2.0 Co-Simulation FMUs whose
//! connections go from a component's output to another component's input (Real variables),
//! with fixed communication steps, under one of two coupling schemes.
//!
//! Each component is loaded with the case-study master's [`Slave`] (fmi-rs), its parameter
//! values of the `.ssd` (or its `.ssv` files) are set in initialization mode (Real and
//! Integer, by the FMU's modelDescription), and the connections are resolved by name.
//!
//! # Schemes
//!
//! **Gauss-Seidel** (default). Every output is taken to feed through (no dependency
//! information is used), so a component comes after the components it reads from; a cycle is
//! broken at the component that comes first in the `.ssd` (order of `<ssd:Elements>`). At
//! each communication point t_k, for each component in that order: get the connected outputs
//! from their components (now) and set them as its inputs. Then `doStep(t_k, h_k)` on every
//! component. For the `.ssp` files of `lvfmu ssp` (guidance, autopilot, plant) the order is
//! guidance, autopilot, plant: the autopilot sees the plant's outputs of t_k and θc(t_k), the
//! plant gets the autopilot's Δc of t_k — the loop of the case-study master
//! ([`crate::master`]). Initialization: the same sweep in initialization mode, then
//! `exitInitializationMode` in that order.
//!
//! **Jacobi** (the scheme of libcosim and Ecos, see `tests/python/test_masters.py`):
//! in initialization mode, N times (`--init-exchange N`, default the number of components):
//! set the transferred inputs, get every connected output, transfer; exit initialization, get
//! and transfer once more. Each step: set the transferred inputs, `doStep` on every component,
//! then get every connected output and transfer. With `--init-exchange 0` nothing is set
//! before the first step (the inputs keep their start values): fmpy's `simulate_ssp`, which
//! sets every input connector to 0.0 for its first step (equal for FMUs whose inputs start at
//! 0, as ours do).
//!
//! # Clocks (the `double` arguments of fmi2DoStep)
//!
//! `product`: t_k = t0 + k·h, h_k = t_k+1 − t_k (the case-study master); `sum`: t_k+1 = t_k + h,
//! h_k = h (Ecos, fmpy's `simulate_ssp`); `ns`: t_k = t0 + (k·round(h·1e9))/1e9, h_k = t_k+1 − t_k
//! (libcosim's int64 nanoseconds). n = round((t_stop − t0)/h) steps.
//!
//! # Output
//!
//! A CSV (fmpy's layout: first column `time`), one row at t0 and one after each communication
//! step, with every Real output connector `component.connector` (as read at that point: after
//! the sweep for Gauss-Seidel, after the transfer for Jacobi).

use anyhow::{anyhow, bail, ensure, Context, Result};
use fmi_rs::model_description::fmi2::Causality;
use std::time::{Duration, Instant};

use super::read::{System, Value};
use crate::master::Slave;

/// The coupling scheme (`--scheme` of `lvfmu simulate --ssp`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scheme {
    /// Sequential at each communication point, in dependency order (the case-study master).
    GaussSeidel,
    /// All components step on the values transferred after the previous step (libcosim, Ecos, fmpy).
    Jacobi,
}

/// How the communication times are computed (`--clock`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Clock {
    /// t_k = t0 + k·h (the case-study master).
    Product,
    /// t_k+1 = t_k + h (Ecos, fmpy's simulate_ssp).
    Sum,
    /// int64 nanoseconds (libcosim).
    Ns,
}

impl Scheme {
    pub const ALL: [Scheme; 2] = [Scheme::GaussSeidel, Scheme::Jacobi];
    pub fn name(self) -> &'static str {
        match self {
            Scheme::GaussSeidel => "gauss-seidel",
            Scheme::Jacobi => "jacobi",
        }
    }
    pub fn help(self) -> &'static str {
        match self {
            Scheme::GaussSeidel => {
                "Sequential at each communication point, in dependency order (the case-study master)"
            }
            Scheme::Jacobi => {
                "All components step on the values transferred after the previous step (libcosim, Ecos, fmpy)"
            }
        }
    }
}

impl Clock {
    pub const ALL: [Clock; 3] = [Clock::Product, Clock::Sum, Clock::Ns];
    pub fn name(self) -> &'static str {
        match self {
            Clock::Product => "product",
            Clock::Sum => "sum",
            Clock::Ns => "ns",
        }
    }
    pub fn help(self) -> &'static str {
        match self {
            Clock::Product => "t_k = t0 + k·h (the case-study master)",
            Clock::Sum => "t_k+1 = t_k + h (Ecos, fmpy's simulate_ssp)",
            Clock::Ns => "int64 nanoseconds (libcosim)",
        }
    }
}

/// Settings of one SSP run.
#[derive(Debug, Clone, Copy)]
pub struct SspOptions {
    pub step: f64,
    pub stop_time: Option<f64>,
    pub scheme: Scheme,
    pub clock: Clock,
    pub init_exchange: Option<usize>,
}

/// A finished SSP run.
#[derive(Debug)]
pub struct SspResult {
    /// `time`, then `component.connector` of every Real output connector.
    pub columns: Vec<String>,
    pub rows: Vec<Vec<f64>>,
    pub steps: usize,
    /// Component order of the Gauss-Seidel sweep (the `.ssd` order for Jacobi).
    pub order: Vec<String>,
    pub wall: Duration,
    pub fmu_time: Duration,
}

impl SspResult {
    pub fn to_csv(&self) -> String {
        let mut s = self.columns.join(",");
        s.push('\n');
        for r in &self.rows {
            let line: Vec<String> = r.iter().map(|x| format!("{x}")).collect();
            s.push_str(&line.join(","));
            s.push('\n');
        }
        s
    }
}

/// A resolved connection: (start component, start vr, end component, end vr, factor, offset).
#[derive(Debug, Clone, Copy)]
struct Link {
    from: usize,
    from_vr: u32,
    to: usize,
    to_vr: u32,
    factor: f64,
    offset: f64,
}

/// The Gauss-Seidel order: Kahn's algorithm on "reads from" (every output taken to feed
/// through), ready components and cycle breaks in `.ssd` order.
fn sweep_order(n: usize, links: &[Link]) -> Vec<usize> {
    let mut done = vec![false; n];
    let mut order = Vec::with_capacity(n);
    while order.len() < n {
        let waiting = |c: usize, done: &[bool]| links.iter().any(|l| l.to == c && l.from != c && !done[l.from]);
        let next = (0..n).find(|&c| !done[c] && !waiting(c, &done)).or_else(|| (0..n).find(|&c| !done[c]));
        let Some(c) = next else { break };
        done[c] = true;
        order.push(c);
    }
    order
}

struct Clocked {
    t0: f64,
    h: f64,
    clock: Clock,
}

impl Clocked {
    /// t_k for the product and ns clocks.
    fn t(&self, k: usize) -> f64 {
        match self.clock {
            Clock::Product | Clock::Sum => self.t0 + k as f64 * self.h,
            Clock::Ns => {
                let ns = (self.h * 1e9).round() as i64;
                self.t0 + ((k as i64) * ns) as f64 / 1e9
            }
        }
    }
}

/// Runs the system `sys`.
pub fn run(sys: &System, o: &SspOptions) -> Result<SspResult> {
    let wall0 = Instant::now();
    ensure!(o.step.is_finite() && o.step > 0.0, "--step {}: expected a step > 0 s", o.step);
    let t0 = sys.start_time;
    let stop = o
        .stop_time
        .or(sys.stop_time)
        .ok_or_else(|| anyhow!("the .ssd has no DefaultExperiment stopTime: give --stop-time"))?;
    ensure!(stop > t0, "stop time {stop} s is not after the start time {t0} s");
    let n = ((stop - t0) / o.step).round() as usize;
    ensure!(n >= 1, "--step {} is longer than the run ({t0} .. {stop} s)", o.step);
    ensure!(!sys.components.is_empty(), "the system has no component");

    let mut slaves = Vec::with_capacity(sys.components.len());
    for c in &sys.components {
        let path = sys.fmu_path(c);
        slaves.push(Slave::load(&path, &c.name).with_context(|| format!("component `{}`", c.name))?);
    }
    let idx = |name: &str| sys.components.iter().position(|c| c.name == name);
    let mut links = Vec::new();
    for c in &sys.connections {
        let what = format!("connection {}.{} → {}.{}", c.start.0, c.start.1, c.end.0, c.end.1);
        let (from, to) = (idx(&c.start.0), idx(&c.end.0));
        let (Some(from), Some(to)) = (from, to) else { bail!("{what}: unknown component") };
        let (fvr, freal, fcaus) = slaves[from]
            .variable(&c.start.1)
            .ok_or_else(|| anyhow!("{what}: `{}` has no variable `{}`", c.start.0, c.start.1))?;
        let (tvr, treal, tcaus) = slaves[to]
            .variable(&c.end.1)
            .ok_or_else(|| anyhow!("{what}: `{}` has no variable `{}`", c.end.0, c.end.1))?;
        ensure!(fcaus == Causality::Output, "{what}: `{}` is not an output of `{}`", c.start.1, c.start.0);
        ensure!(tcaus == Causality::Input, "{what}: `{}` is not an input of `{}`", c.end.1, c.end.0);
        ensure!(freal && treal, "{what}: only Real connections are supported");
        links.push(Link { from, from_vr: fvr, to, to_vr: tvr, factor: c.factor, offset: c.offset });
    }
    let mut columns = vec!["time".to_string()];
    let mut rec: Vec<Vec<u32>> = Vec::new();
    for (c, s) in sys.components.iter().zip(&slaves) {
        let mut vrs = Vec::new();
        for k in c.connectors.iter().filter(|k| k.kind == "output") {
            if let Some((vr, true, Causality::Output)) = s.variable(&k.name) {
                vrs.push(vr);
                columns.push(format!("{}.{}", c.name, k.name));
            }
        }
        rec.push(vrs);
    }
    let order = match o.scheme {
        Scheme::GaussSeidel => sweep_order(slaves.len(), &links),
        Scheme::Jacobi => (0..slaves.len()).collect(),
    };

    // Initialization mode and parameters.
    for s in slaves.iter_mut() {
        s.enter_init(stop)?;
    }
    for (c, s) in sys.components.iter().zip(slaves.iter_mut()) {
        for (name, v) in &c.parameters {
            if s.variable(name).is_none() {
                bail!("component `{}`: parameter `{name}`: no such variable in its modelDescription", c.name);
            }
            if let Value::Boolean(_) = v {
                bail!("component `{}`: Boolean parameter `{name}` is not supported (Real, Integer)", c.name);
            }
            s.set_param(name, v.as_f64()).with_context(|| format!("component `{}`: parameter `{name}`", c.name))?;
        }
    }

    let get = |slaves: &mut [Slave], l: &Link| -> Result<f64> {
        let mut x = [f64::NAN];
        slaves[l.from].get_reals(&[l.from_vr], &mut x)?;
        Ok(l.factor * x[0] + l.offset)
    };
    let sweep = |slaves: &mut [Slave]| -> Result<()> {
        for &c in &order {
            for l in links.iter().filter(|l| l.to == c) {
                let x = get(slaves, l)?;
                slaves[c].set_reals(&[l.to_vr], &[x])?;
            }
        }
        Ok(())
    };
    let mut transferred: Vec<Option<f64>> = vec![None; links.len()];
    let set_inputs = |slaves: &mut [Slave], tr: &[Option<f64>]| -> Result<()> {
        for (l, x) in links.iter().zip(tr) {
            if let Some(x) = x {
                slaves[l.to].set_reals(&[l.to_vr], &[*x])?;
            }
        }
        Ok(())
    };
    let get_and_transfer = |slaves: &mut [Slave], tr: &mut [Option<f64>]| -> Result<()> {
        for (l, x) in links.iter().zip(tr.iter_mut()) {
            *x = Some(get(slaves, l)?);
        }
        Ok(())
    };
    let record = |slaves: &mut [Slave], t: f64| -> Result<Vec<f64>> {
        let mut row = vec![t];
        for (s, vrs) in slaves.iter_mut().zip(&rec) {
            let mut y = vec![0.0; vrs.len()];
            if !vrs.is_empty() {
                s.get_reals(vrs, &mut y)?;
            }
            row.extend(y);
        }
        Ok(row)
    };

    let exchanges = o.init_exchange.unwrap_or(slaves.len());
    match o.scheme {
        Scheme::GaussSeidel => {
            sweep(&mut slaves)?;
            for &c in &order {
                slaves[c].exit_init()?;
            }
        }
        Scheme::Jacobi => {
            for _ in 0..exchanges {
                set_inputs(&mut slaves, &transferred)?;
                get_and_transfer(&mut slaves, &mut transferred)?;
            }
            for s in slaves.iter_mut() {
                s.exit_init()?;
            }
            if exchanges > 0 {
                get_and_transfer(&mut slaves, &mut transferred)?;
            }
        }
    }
    let clock = Clocked { t0, h: o.step, clock: o.clock };
    let mut rows = Vec::with_capacity(n + 1);
    let mut t = t0;
    if o.scheme == Scheme::GaussSeidel {
        sweep(&mut slaves)?;
    }
    rows.push(record(&mut slaves, t)?);
    for k in 0..n {
        let (t_next, h) = match o.clock {
            Clock::Sum => (t + o.step, o.step),
            Clock::Product | Clock::Ns => {
                let tn = clock.t(k + 1);
                (tn, tn - t)
            }
        };
        if o.scheme == Scheme::Jacobi {
            set_inputs(&mut slaves, &transferred)?;
        }
        for &c in &order {
            slaves[c].do_step(t, h).with_context(|| format!("component `{}` at t = {t} s", sys.components[c].name))?;
        }
        t = t_next;
        match o.scheme {
            Scheme::GaussSeidel => sweep(&mut slaves)?,
            Scheme::Jacobi => get_and_transfer(&mut slaves, &mut transferred)?,
        }
        rows.push(record(&mut slaves, t)?);
    }
    let fmu_time = slaves.iter().map(|s| s.calls).sum();
    Ok(SspResult {
        columns,
        rows,
        steps: n,
        order: order.iter().map(|&c| sys.components[c].name.clone()).collect(),
        wall: wall0.elapsed(),
        fmu_time,
    })
}
