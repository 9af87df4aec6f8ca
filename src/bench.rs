//! `railsweep bench`: a fixed workload on each available back end, reporting
//! variant-steps per second and, from a counted number of floating-point operations per
//! step, the achieved GFLOP/s. Speed is measured here, never asserted in tests.
//!
//! Workloads ([`WORKLOADS`]), each a 64 × 64 grid of conicity 0.02–0.4 × `primary.kx`
//! 1e5–1e8 N/m (log), 2,000 RK4 steps of 0.5 ms:
//!
//! * `linear-bogie` (issue 3, the default): the linear bogie of `vehicle = bogie`
//!   (solid axles, linear contact, no gravitational stiffness, no spin creep, no
//!   suspension damping) at 30 m/s, `sweeps/bench-linear-bogie.toml`;
//! * `curving-bogie`: the same bogie with every term on (saturated and flange contact,
//!   all optional terms, damping, the wheel-load transfer) entering a 600 m curve at 60 km/h,
//!   `sweeps/bench-curving-bogie.toml`;
//! * `curving-bogie-lqr`: `curving-bogie` with active yaw control (`control.kind =
//!   lqr`, seed 001's weights; each variant's gain designed at its speed before the
//!   timing), the cost of u = −K x in every RK4 stage ([`CONTROLLED`]);
//! * `linear-stability`: the `linear_stability` scenario (eigenvalues on the CPU in
//!   `f64`, no time run) on the preset's damped bogie, 32 × 32 variants,
//!   `sweeps/bench-linear-stability.toml`; reported in variants per second
//!   ([`linear_stability`]).

use crate::engine::{Backend, Run, Stepper};
use crate::physics::dynamics::State;
use crate::physics::real::Real;
use crate::physics::Vehicle;
use crate::sweep::Sweep;
use std::cell::Cell;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// The bench workloads, embedded so that they cannot drift: (name, sweep file, text).
pub const WORKLOADS: &[(&str, &str, &str)] = &[
    (
        "linear-bogie",
        "sweeps/bench-linear-bogie.toml",
        include_str!("../sweeps/bench-linear-bogie.toml"),
    ),
    (
        "curving-bogie",
        "sweeps/bench-curving-bogie.toml",
        include_str!("../sweeps/bench-curving-bogie.toml"),
    ),
];

/// A workload that is another workload with parameters set on top: not a copy of its
/// sweep file, so that the two differ in exactly these settings.
pub struct Derived {
    /// Its name.
    pub name: &'static str,
    /// The workload it starts from ([`WORKLOADS`]).
    pub base: &'static str,
    /// The `key = value` settings applied to every variant.
    pub settings: &'static [(&'static str, &'static str)],
}

/// The derived workloads.
pub const DERIVED: &[Derived] = &[Derived {
    name: "curving-bogie-lqr",
    base: "curving-bogie",
    settings: CONTROLLED,
}];

/// The settings of the `curving-bogie-lqr` workload.
pub const CONTROLLED: &[(&str, &str)] = &[("control.kind", "lqr")];

/// The names of every time-domain workload, [`WORKLOADS`] then [`DERIVED`].
pub fn workload_names() -> Vec<&'static str> {
    WORKLOADS
        .iter()
        .map(|w| w.0)
        .chain(DERIVED.iter().map(|d| d.name))
        .collect()
}

/// The `linear_stability` bench workload (not a time run: [`linear_stability`]).
pub const LINEAR_STABILITY: (&str, &str, &str) = (
    "linear-stability",
    "sweeps/bench-linear-stability.toml",
    include_str!("../sweeps/bench-linear-stability.toml"),
);

/// What [`linear_stability`] measured.
#[derive(Clone, Debug, serde::Serialize)]
pub struct LinearMeasurement {
    /// The workload.
    pub workload: String,
    /// Where it ran.
    pub backend: String,
    /// Variants per run.
    pub variants: u64,
    /// Whole runs timed.
    pub runs: u32,
    /// Median wall time of a run [s].
    pub seconds: f64,
    /// Variants per second at the median.
    pub variants_per_s: f64,
    /// Variants per second of the fastest run.
    pub best_variants_per_s: f64,
    /// Eigenvalue problems per variant (mean).
    pub eigen_solves_per_variant: f64,
    /// Variants per second of the reference: [`crate::stability::critical_speed`]
    /// (`railsweep linear`'s search, every 0.5 m/s with every band named) on the same
    /// variants and range, one run.
    pub reference_variants_per_s: f64,
}

/// Times the `linear_stability` workload: every variant's cells on rayon, as
/// `railsweep run` computes them, whole runs until [`MEASURE_SECONDS`] have passed.
pub fn linear_stability() -> anyhow::Result<LinearMeasurement> {
    use rayon::prelude::*;
    let (name, file, text) = LINEAR_STABILITY;
    let sweep =
        Sweep::parse(text, std::path::Path::new(file)).map_err(|e| anyhow::anyhow!("{e}"))?;
    let n = sweep.len();
    let search = sweep.scenario.search;
    let solves_col = crate::scenario::ScenarioKind::LinearStability
        .column("eigen_solves")
        .expect("a column");
    let run_once = || -> f64 {
        (0..n)
            .into_par_iter()
            .map(|i| {
                crate::scenario::linear_stability::cells(&sweep.variant(i), search)[solves_col]
                    .number()
            })
            .sum()
    };
    let solves = run_once();
    let mut times = Vec::new();
    let start = std::time::Instant::now();
    while times.is_empty() || start.elapsed().as_secs_f64() < MEASURE_SECONDS {
        let t = std::time::Instant::now();
        std::hint::black_box(run_once());
        times.push(t.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    let median = times[times.len() / 2];
    let t = std::time::Instant::now();
    let found: usize = (0..n)
        .into_par_iter()
        .map(|i| {
            crate::stability::critical_speed(&sweep.variant(i), search.from, search.to)
                .map_or(0, |c| c.critical_speed_m_s.is_some() as usize)
        })
        .sum();
    std::hint::black_box(found);
    let reference = t.elapsed().as_secs_f64();
    Ok(LinearMeasurement {
        workload: name.to_string(),
        backend: crate::results::cpu_scenario_backend(),
        variants: n,
        runs: times.len() as u32,
        seconds: median,
        variants_per_s: n as f64 / median,
        best_variants_per_s: n as f64 / times[0],
        eigen_solves_per_variant: solves / n as f64,
        reference_variants_per_s: n as f64 / reference,
    })
}

/// The default bench workload (issue 3): the linear bogie, every optional term off.
pub const WORKLOAD: &str = WORKLOADS[0].2;

thread_local! {
    static FLOPS: Cell<u64> = const { Cell::new(0) };
}

/// An `f64` that counts its arithmetic operations (+ − × ÷ √; selects and negation are free).
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd)]
pub struct Counted(pub f64);

fn tick() {
    FLOPS.with(|c| c.set(c.get() + 1));
}

macro_rules! counted_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for Counted {
            type Output = Counted;
            fn $f(self, o: Counted) -> Counted {
                tick();
                Counted(self.0 $op o.0)
            }
        }
    };
}
counted_op!(Add, add, +);
counted_op!(Sub, sub, -);
counted_op!(Mul, mul, *);
counted_op!(Div, div, /);

impl Neg for Counted {
    type Output = Counted;
    fn neg(self) -> Counted {
        Counted(-self.0)
    }
}

impl Real for Counted {
    fn c(x: f64) -> Self {
        Counted(x)
    }
    fn to_f64(self) -> f64 {
        self.0
    }
    fn sqrt(self) -> Self {
        tick();
        Counted(self.0.sqrt())
    }
    fn select_lt(a: Self, b: Self, x: Self, y: Self) -> Self {
        if a.0 < b.0 {
            x
        } else {
            y
        }
    }
    fn is_finite(self) -> bool {
        self.0.is_finite()
    }
    fn floor(self) -> Self {
        Counted(self.0.floor())
    }
    type Table = crate::physics::contact_table::TableRef;
    fn gather(t: Self::Table, row: Self, col: usize) -> Self {
        Counted(f64::gather(t, row.0, col))
    }
    fn table_of(t: Self::Table) -> Self::Table {
        t
    }
    crate::bool_flags!();
}

/// Floating-point operations of one step of variant `p` (RK4, accumulators, clutch switch),
/// counted by running that step over [`Counted`].
pub fn flops_per_step(p: &crate::params::Params) -> anyhow::Result<u64> {
    let veh = Vehicle::<Counted>::from_params(p)?;
    let mut s = State::<Counted>::zero();
    s.x[0] = Counted(0.005);
    let mut st = Stepper::<Counted>::new();
    FLOPS.with(|c| c.set(0));
    // A typical step: inside the metrics window, neither first nor last of its verdict
    // window.
    let mut run = crate::engine::Run::new(2000, 0.003, 0.005);
    run.window_start = 0;
    st.step(&veh, veh.config, &mut s, 1, &run, Counted(0.003));
    Ok(FLOPS.with(|c| c.get()))
}

/// One bench measurement: the workload run repeatedly, timed run by run.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Measurement {
    /// Back end name.
    pub backend: String,
    /// Workload name ([`WORKLOADS`]).
    pub workload: String,
    /// Variants.
    pub variants: u64,
    /// Steps per variant.
    pub steps: u32,
    /// Timed runs of the whole workload.
    pub runs: u32,
    /// Median wall time of one run [s].
    pub seconds: f64,
    /// Variant-steps per second of the median run.
    pub variant_steps_per_s: f64,
    /// Variant-steps per second of the fastest run.
    pub best_variant_steps_per_s: f64,
    /// Achieved GFLOP/s of the median run, from the counted operations per step.
    pub gflops: f64,
}

/// Timed runs continue until this much wall time has been spent (at least one run).
pub const MEASURE_SECONDS: f64 = 3.0;
/// Most timed runs.
pub const MAX_RUNS: u32 = 200;

/// The variants and run of the workload `name` (one of [`WORKLOADS`]).
pub fn workload(name: &str, steps: Option<u32>) -> anyhow::Result<(Vec<Vehicle<f32>>, Run, u64)> {
    let (base, extra) = match DERIVED.iter().find(|d| d.name == name) {
        Some(d) => (d.base, d.settings),
        None => (name, &[][..]),
    };
    let (_, file, text) = WORKLOADS.iter().find(|w| w.0 == base).ok_or_else(|| {
        anyhow::anyhow!(
            "no bench workload {name} (one of {})",
            workload_names().join(", ")
        )
    })?;
    let mut sweep =
        Sweep::parse(text, std::path::Path::new(file)).map_err(|e| anyhow::anyhow!("{e}"))?;
    for (key, value) in extra {
        sweep
            .base
            .set_text(key, value)
            .map_err(|e| anyhow::anyhow!("{name}: {key} = {value}: {e}"))?;
    }
    let dt = sweep.base.get(crate::params::P::TimeStep);
    let steps = steps.unwrap_or_else(|| sweep.scenario.explicit_steps(dt).unwrap_or(2000));
    let vehicles = (0..sweep.len())
        .map(|i| Vehicle::<f32>::from_params(&sweep.variant(i)))
        .collect::<Result<Vec<_>, _>>()?;
    let flops = flops_per_step(&sweep.variant(0))?;
    Ok((
        vehicles,
        Run::new(steps, sweep.scenario.threshold, sweep.scenario.disturbance),
        flops,
    ))
}

/// Times `backend` on the workload: a short warm-up run, then whole runs until
/// [`MEASURE_SECONDS`] have passed (a shared machine's load varies from run to run; the
/// median is the figure to quote, the best shows what the machine gives when quiet).
pub fn measure(
    backend: &mut dyn Backend,
    workload: &str,
    vehicles: &[Vehicle<f32>],
    run: &Run,
    flops: u64,
) -> anyhow::Result<Measurement> {
    let warm = Run::new(10, run.threshold as f64, run.disturbance as f64);
    backend.run(&vehicles[..vehicles.len().min(256)], &warm, &mut |_| {})?;
    let mut times = Vec::new();
    let total = std::time::Instant::now();
    while times.is_empty()
        || (total.elapsed().as_secs_f64() < MEASURE_SECONDS && times.len() < MAX_RUNS as usize)
    {
        let start = std::time::Instant::now();
        backend.run(vehicles, run, &mut |_| {})?;
        times.push(start.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    let median = times[times.len() / 2];
    let vs = vehicles.len() as f64 * run.steps as f64;
    Ok(Measurement {
        backend: backend.name(),
        workload: workload.to_string(),
        variants: vehicles.len() as u64,
        steps: run.steps,
        runs: times.len() as u32,
        seconds: median,
        variant_steps_per_s: vs / median,
        best_variant_steps_per_s: vs / times[0],
        gflops: vs * flops as f64 / median / 1e9,
    })
}
