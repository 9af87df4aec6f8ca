//! Single-variant time histories (the `simulate` command): RK4 in `f64` from an initial
//! lateral disturbance of every wheelset, recorded to CSV (one column per state, then
//! each wheel's lateral rail force, frictional power and load ratio, units in the
//! header) and plotted to PNG (wheelset lateral displacements and yaw angles, as
//! Cho & Kwak 2012 Figs 5–12, plus frame displacements when there are frames).
//!
//! The wheel quantities of a row are those the engine's accumulators see at the start
//! of the step from that row's state ([`crate::physics::dynamics::Probe`]), so a history
//! recorded at every step recomputes every metric of `stability_at_speed` from rows
//! 0 .. steps − 1 (the row at `steps` is the final state, which no step starts from).

use crate::params::{ParamError, Params, P};
use crate::physics::dynamics::{integrate, rhs_probe, Divergence, Probe, State, StepConsts};
use crate::physics::vehicle::{ws, Config, BODY_STRIDE, FR_BASE, N_STATE, WS_STRIDE};
use crate::physics::Vehicle;
use crate::render::{Figure, Panel, Series};
use crate::stability;
use std::io::Write;
use std::path::Path;

/// RK4's stability limit along the negative real axis, |λ h| ≤ 2.785 (≈ 2.83 on the
/// imaginary axis); 2.7 leaves a small margin.
pub const RK4_LIMIT: f64 = 2.7;

/// How the fastest linear mode behind [`rk4_step_limit`] was found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RadiusSource {
    /// The spectral radius of the linearised system (bounded eigenvalue path).
    Eigenvalues,
    /// The eigenvalue problem failed: a Gershgorin bound of the balanced Jacobian, an
    /// upper bound on the spectral radius (so the step limit is conservative).
    GershgorinBound,
}

/// The largest stable RK4 step of a variant and where it comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepLimit {
    /// Largest stable step [s] (infinite when nothing moves).
    pub limit: f64,
    /// The fastest rate it is derived from [1/s].
    pub radius: f64,
    /// How `radius` was found.
    pub source: RadiusSource,
}

/// Largest stable RK4 step for the variant at its speed [s]: from the spectral radius
/// of the linearised system, and of the two stiff elements the linearisation does not
/// see — the rail spring behind the flange clearance (√(K_r / m) of the wheelset) and a
/// slipping DCW clutch's spring relaxing through its damper (K / d). Always ends: the
/// eigenvalues come from the bounded path of [`crate::eigen`], and where that fails the
/// Gershgorin bound of the Jacobian stands in (conservative).
pub fn rk4_step_limit(p: &Params) -> Result<StepLimit, ParamError> {
    let lin = stability::linearise(p, p.get(P::Speed))?;
    let (mut radius, source) = match crate::eigen::eigenvalues(&lin.jacobian) {
        Ok(s) => (
            s.values
                .iter()
                .map(|&(r, i)| (r * r + i * i).sqrt())
                .fold(0.0, f64::max),
            RadiusSource::Eigenvalues,
        ),
        Err(_) => (
            crate::eigen::spectral_radius_bound(&lin.jacobian),
            RadiusSource::GershgorinBound,
        ),
    };
    if p.flag(P::FlangeEnabled) {
        radius = radius.max((p.get(P::FlangeRailStiffness) / p.get(P::WheelsetMass)).sqrt());
    }
    if p.choice(P::WheelsetKind) == 2 && p.get(P::ClutchDamping) > 0.0 {
        radius = radius.max(p.get(P::ClutchStiffness) / p.get(P::ClutchDamping));
    }
    let limit = if radius > 0.0 {
        RK4_LIMIT / radius
    } else {
        f64::INFINITY
    };
    Ok(StepLimit {
        limit,
        radius,
        source,
    })
}

/// Checks `solver.time_step` against [`rk4_step_limit`]; the error says what to set.
pub fn check_time_step(p: &Params) -> Result<(), ParamError> {
    let StepLimit { limit, source, .. } = rk4_step_limit(p)?;
    let h = p.get(P::TimeStep);
    if h > limit {
        let how = match source {
            RadiusSource::Eigenvalues => "",
            RadiusSource::GershgorinBound => {
                " (a conservative bound: the eigenvalue iteration did not converge)"
            }
        };
        // A controlled variant's linear model is its closed loop (the gain is part of
        // the vehicle), whose fastest mode no weight of the design moves much.
        let whose = if p.choice(P::ControlKind) == 1 {
            " of the controlled vehicle (`control.kind` = lqr)"
        } else {
            ""
        };
        return Err(ParamError::Inconsistent(format!(
            "`solver.time_step` = {:.4} ms is above the RK4 stability limit {:.4} ms of this variant{how} (its fastest linear mode{whose}, {:.0} 1/s, would blow up numerically); set `--set solver.time_step={:.3}ms` or smaller",
            h * 1e3,
            limit * 1e3,
            RK4_LIMIT / limit,
            (limit * 0.9 * 1e3 * 1000.0).floor() / 1000.0
        )));
    }
    Ok(())
}

/// A recorded time history.
#[derive(Clone, Debug)]
pub struct History {
    /// Vehicle structure.
    pub config: Config,
    /// Recorded state indices (into the full layout).
    pub states: Vec<usize>,
    /// Time of each row [s].
    pub t: Vec<f64>,
    /// One row per recorded time, values of `states`.
    pub rows: Vec<Vec<f64>>,
    /// One row per recorded time: for each wheelset, the [`WHEEL_COLUMNS`] of its left
    /// then its right wheel, from the state of the same row of `rows`.
    pub wheels: Vec<Vec<f64>>,
    /// Set when the run stopped early.
    pub diverged: Option<Divergence>,
}

/// The per-wheel quantities of a history row: name suffix, unit, meaning.
pub const WHEEL_COLUMNS: [(&str, &str, &str); 4] = [
    (
        "q",
        "N",
        "lateral rail force on the wheel, creep plus flange (the Y of Y/Q)",
    ),
    (
        "power",
        "W",
        "frictional power in the wheel's contact, creep force x creep velocity",
    ),
    (
        "load",
        "1",
        "the wheel's vertical load over the static wheel load W/2 (1 without load transfer)",
    ),
    (
        "contact_pos",
        "m",
        "the contact point on the wheel's profile from its taping line, positive toward the field side (cone model: the tread point, -y on the left wheel, +y on the right)",
    ),
];

/// The wheel quantities at time `t` from state `s`: the probe of the right-hand side,
/// as the first RK4 stage of a step from `s` computes it. Per wheelset: q, power, load,
/// contact position of the left wheel, then of the right ([`WHEEL_COLUMNS`]); after every wheelset's,
/// each wheelset's clutch slip flag (1 while a DCW's clutch slips, else 0), then with
/// active control each wheelset's control torque u = −K x [N·m].
fn wheel_values(veh: &Vehicle<f64>, t: f64, s: &State<f64>) -> Vec<f64> {
    let mut dx = [0.0; N_STATE];
    let mut probe = Probe::zero();
    let u = [0.0; crate::physics::vehicle::MAX_WS];
    rhs_probe::<f64, Config, true>(
        veh,
        veh.config,
        t,
        &s.x,
        &s.modes,
        Some(&u),
        &mut dx,
        &mut probe,
    );
    let n_ws = veh.config.n_ws();
    (0..n_ws)
        .flat_map(|i| {
            [
                probe.q_l[i],
                probe.p_l[i],
                probe.load_l[i],
                probe.pos_l[i],
                probe.q_r[i],
                probe.p_r[i],
                probe.load_r[i],
                probe.pos_r[i],
            ]
        })
        .chain(probe.slip[..n_ws].iter().copied())
        .chain(
            probe.control[..n_ws]
                .iter()
                .copied()
                .filter(|_| veh.config.terms.control),
        )
        .collect()
}

/// A speed ramp to replay (`critical_speed` with `method = "ramp"`): the sweep's
/// settings and the rate of the run (the sweep's, or half of it).
#[derive(Clone, Copy, Debug)]
pub struct RampRun {
    /// The sweep's ramp.
    pub settings: crate::sweep::RampSettings,
    /// Deceleration of this run [m/s²].
    pub rate: f64,
}

/// Integrates `duration` seconds from every wheelset displaced by `disturbance` [m]
/// (with a `ramp`, the leading wheelset only, and the speed falling from the speed of
/// `p` as the engine's ramp runs do), recording every `record_every` seconds (rounded
/// to whole steps, at least one; 0 records every step).
pub fn run(
    p: &Params,
    duration: f64,
    disturbance: f64,
    record_every: f64,
    ramp: Option<&RampRun>,
) -> Result<History, ParamError> {
    check_time_step(p)?;
    let mut veh = Vehicle::<f64>::from_params(p)?;
    if let Some(r) = ramp {
        veh = veh.with_ramp(r.rate, r.settings.hold, r.settings.to_speed);
    }
    let cfg = veh.config;
    let dt = p.get(P::TimeStep);
    let h = StepConsts::new(dt);
    let steps = (duration / dt).round() as u32;
    let every = ((record_every / dt).round() as u32).max(1);
    let states = cfg.active_states(true);
    let mut s = State::zero();
    let disturbed = if ramp.is_some() { 1 } else { cfg.n_ws() };
    for i in 0..disturbed {
        s.x[i * WS_STRIDE + ws::Y] = disturbance;
    }
    // The wheel quantities of a step from a row: with a ramp, the step's constants are
    // those at the speed of its middle (as in `rk4_step_probe`).
    let step_veh = |time: f64| match ramp {
        Some(_) => veh.at_time(true, time + 0.5 * dt),
        None => veh,
    };
    let mut t = vec![0.0];
    let mut rows = vec![states.iter().map(|&i| s.x[i]).collect::<Vec<_>>()];
    let mut wheels = vec![wheel_values(&step_veh(0.0), 0.0, &s)];
    let r = integrate(&veh, &h, &mut s, 0, steps, |n, st| {
        if n % every == 0 || n == steps {
            // The time as the engine forms it, from the step index.
            let time = n as f64 * dt;
            t.push(time);
            rows.push(states.iter().map(|&i| st.x[i]).collect());
            wheels.push(wheel_values(&step_veh(time), time, st));
        }
    });
    Ok(History {
        config: cfg,
        states,
        t,
        rows,
        wheels,
        diverged: r.err(),
    })
}

/// Writes `bytes` to `path` through a temporary file in the same folder, so a failure
/// never leaves a half-written file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = match dir {
        Some(d) => d.join(format!(".{name}.tmp")),
        None => Path::new(&format!(".{name}.tmp")).to_path_buf(),
    };
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

impl History {
    /// CSV text: a header `t [s],ws1.y [m],...,ws1.q_l [N],...` (the states, then
    /// every wheel's [`WHEEL_COLUMNS`], then every wheelset's `clutch_slip` flag, then
    /// with active control every wheelset's `control_torque`) then one row per record.
    pub fn to_csv(&self) -> String {
        let mut out = String::from("t [s]");
        for &i in &self.states {
            let (n, u) = Config::state_name(i);
            out.push_str(&format!(",{n} [{u}]"));
        }
        for i in 0..self.config.n_ws() {
            for side in ["l", "r"] {
                for (name, unit, _) in WHEEL_COLUMNS {
                    out.push_str(&format!(",ws{}.{name}_{side} [{unit}]", i + 1));
                }
            }
        }
        for i in 0..self.config.n_ws() {
            out.push_str(&format!(",ws{}.clutch_slip [1]", i + 1));
        }
        if self.config.terms.control {
            for i in 0..self.config.n_ws() {
                out.push_str(&format!(",ws{}.control_torque [N*m]", i + 1));
            }
        }
        out.push('\n');
        for ((t, row), wheels) in self.t.iter().zip(&self.rows).zip(&self.wheels) {
            out.push_str(&format!("{t}"));
            for v in row.iter().chain(wheels) {
                out.push_str(&format!(",{v:e}"));
            }
            out.push('\n');
        }
        out
    }

    fn column(&self, index: usize, scale: f64) -> Option<Vec<f64>> {
        let k = self.states.iter().position(|&i| i == index)?;
        Some(self.rows.iter().map(|r| r[k] * scale).collect())
    }

    /// The plot: wheelset lateral displacement [mm], wheelset yaw [mrad], frame lateral [mm].
    pub fn figure(&self, title: &str) -> Figure {
        let mut panels = Vec::new();
        let ws_series = |offset: usize, scale: f64, what: &str| {
            (0..self.config.n_ws())
                .filter_map(|i| {
                    self.column(i * WS_STRIDE + offset, scale).map(|y| {
                        Series::new(format!("wheelset {} {what}", i + 1), self.t.clone(), y)
                    })
                })
                .collect::<Vec<_>>()
        };
        panels.push(Panel {
            title: "Wheelset lateral displacements".into(),
            x_label: "time [s]".into(),
            y_label: "y [mm]".into(),
            series: ws_series(ws::Y, 1e3, "y"),
            x_log: false,
            ..Panel::default()
        });
        panels.push(Panel {
            title: "Wheelset yaw angles".into(),
            x_label: "time [s]".into(),
            y_label: "yaw [mrad]".into(),
            series: ws_series(ws::PSI, 1e3, "yaw"),
            x_log: false,
            ..Panel::default()
        });
        if self.config.n_fr() > 0 {
            panels.push(Panel {
                title: "Bogie frame lateral displacements".into(),
                x_label: "time [s]".into(),
                y_label: "y [mm]".into(),
                series: (0..self.config.n_fr())
                    .filter_map(|j| {
                        self.column(FR_BASE + j * BODY_STRIDE, 1e3)
                            .map(|y| Series::new(format!("frame {} y", j + 1), self.t.clone(), y))
                    })
                    .collect(),
                x_log: false,
                ..Panel::default()
            });
        }
        Figure {
            width: 1000,
            height: 300 * panels.len() as u32 + 40,
            title: title.to_string(),
            subtitle: String::new(),
            panels,
        }
    }
}
