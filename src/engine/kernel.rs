//! The GPU kernel of one vehicle shape, generated from the Rust model.
//!
//! [`generate`] runs the very step the CPU back end runs ([`super::Stepper::step_at`])
//! once over the recording scalar of [`super::trace`], for one [`Shape`] (vehicle and
//! wheelset kind, which fix the equations' structure and the state slots), and writes
//! what it recorded into the frame `shaders/kernel.wgsl`. The configuration's switches
//! (saturated contact, flange, track input, the optional terms) are run-time
//! conditions of the kernel ([`crate::physics::real::Real::switch`]), read from the
//! uniforms: one kernel serves all 256 settings of them, as the CPU's compile-time
//! shapes do (`Fixed<VEH, WS, TRACK>`), so that a batch needs at most 15 kernels however its
//! switches vary (a random batch of 1,080 variants has about 900 distinct
//! configurations). The generated code:
//!
//! * the WGSL structs from the one layout description of `engine::layout`
//!   ([`FLAT_FIELDS`], [`UNIFORM_FIELDS`]);
//! * before the step loop, the per-variant constants the step uses, loaded once
//!   (`let v_f11 = vehicles[vid].f11;`), and the states, clutch modes and
//!   accumulators it carries, as scalar `var`s (no run-time-indexed array anywhere, so
//!   that the driver can keep them in registers);
//! * the step: one `let` per recorded operation, in the order Rust performs them, each
//!   `+ − × ÷ √` through the rounding fence (`add`, `sub`, `mul`, `div`, `sqrt_q`),
//!   each select as WGSL `select`, constants as `f32` literals that round-trip exactly;
//!   a comment names the Rust function each block comes from;
//! * the divergence test of [`super::within_bounds`] over the shape's active slots;
//! * after the loop, the stores of everything the step changes.
//!
//! Because each recorded node is one correctly rounded `f32` operation of the CPU's
//! own sequence, the fenced kernel gives the CPU's bits (docs/consistency.md).

use super::gpu::Arithmetic;
use super::layout::{Flat, FLAT_FIELDS, N_FLAT, UNIFORM_FIELDS};
use super::trace::{self, Graph, Op, Sym};
use super::Stepper;
use crate::physics::accumulators::{accum_names, Accum, StepFlags, N_ACCUM};
use crate::physics::real::Real;
use crate::physics::vehicle::{
    ws, Config, Terms, VehicleKind, WheelsetKind, MAX_WS, N_STATE, SWITCHES, WS_STRIDE,
};
use crate::physics::State;
use std::fmt::Write;

/// The frame the generated parts go into.
pub const FRAME: &str = include_str!("../../shaders/kernel.wgsl");
/// The exact rounding fence (docs/consistency.md).
pub const FENCE_EXACT: &str = include_str!("../../shaders/fence_exact.wgsl");
/// The identity fence: faster, not bit-identical.
pub const FENCE_FAST: &str = include_str!("../../shaders/fence_fast.wgsl");

/// What a kernel input is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Input {
    /// Element `elem` of field `field` of [`FLAT_FIELDS`].
    Flat { field: usize, elem: usize },
    /// State slot k.
    State(usize),
    /// Clutch mode of wheelset slot i.
    Mode(usize),
    /// Accumulator k of the flat layout.
    Accum(usize),
    /// The step index as a number.
    StepIndex,
    /// The crossing threshold.
    Threshold,
}

impl Input {
    /// The WGSL name of the input's value in the kernel.
    fn name(self) -> String {
        match self {
            Input::Flat { field, elem } => {
                let (name, len, _) = FLAT_FIELDS[field];
                if len == 1 {
                    format!("v_{name}")
                } else {
                    format!("v_{name}_{elem}")
                }
            }
            Input::State(k) => format!("x{k}"),
            Input::Mode(i) => format!("m{i}"),
            Input::Accum(k) => format!("a{k}"),
            Input::StepIndex => "n_f".into(),
            Input::Threshold => "U.threshold".into(),
        }
    }
}

/// What a kernel is generated for: the vehicle and wheelset kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Shape {
    /// The vehicle configuration.
    pub vehicle: VehicleKind,
    /// The wheelset kind.
    pub wheelset: WheelsetKind,
}

impl Shape {
    /// The shape of a configuration.
    pub fn of(cfg: &Config) -> Shape {
        Shape {
            vehicle: cfg.vehicle,
            wheelset: cfg.wheelset,
        }
    }

    /// Every shape.
    pub fn all() -> impl Iterator<Item = Shape> {
        VehicleKind::ALL.into_iter().flat_map(|vehicle| {
            WheelsetKind::ALL
                .into_iter()
                .map(move |wheelset| Shape { vehicle, wheelset })
        })
    }

    /// A configuration of this shape with every switch `on` (the recording does not
    /// depend on them: they are run-time conditions).
    pub fn config(&self, on: bool) -> Config {
        Config {
            vehicle: self.vehicle,
            wheelset: self.wheelset,
            saturated: on,
            flange: on,
            track: on,
            profiles: on,
            terms: Terms {
                gravity: on,
                spin_creep: on,
                roll: on,
                gyro: on,
                damping: on,
                load_transfer: on,
                ramp: on,
                control: on,
            },
        }
    }
}

/// What one kernel is generated for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Target {
    /// Every configuration of a shape: the switches are run-time conditions read from
    /// the uniforms (compiled once per shape; what a mixed batch runs).
    Shape(Shape),
    /// One configuration, its switches baked in: a switched-off term is not in the
    /// kernel at all and no switch is tested at run time. Smaller and faster (3.5x on
    /// lavapipe on the linear-bogie bench workload, docs/performance.md), but one
    /// kernel per configuration: the GPU back end compiles it only for a configuration
    /// that has already run for longer than its shape's kernel took to compile
    /// (`engine::gpu::Bake`).
    Config(Config),
}

impl Target {
    /// The shape the kernel integrates.
    pub fn shape(&self) -> Shape {
        match self {
            Target::Shape(s) => *s,
            Target::Config(c) => Shape::of(c),
        }
    }
}

impl std::fmt::Display for Target {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Target::Shape(s) => write!(f, "{s}"),
            Target::Config(c) => {
                let bits = c.switch_bits();
                let on: Vec<&str> = SWITCHES
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| bits & (1 << i) != 0)
                    .map(|(_, n)| *n)
                    .collect();
                write!(
                    f,
                    "{}, switches baked in (on: {})",
                    Shape::of(c),
                    if on.is_empty() {
                        "none".to_string()
                    } else {
                        on.join(", ")
                    }
                )
            }
        }
    }
}

impl std::fmt::Display for Shape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:?} with {:?} wheelsets", self.vehicle, self.wheelset)
    }
}

/// A generated kernel.
#[derive(Clone, Debug)]
pub struct Kernel {
    /// What it integrates.
    pub target: Target,
    /// The complete WGSL module.
    pub source: String,
    /// Arithmetic operations (+ − × ÷ √) in one step.
    pub flops: usize,
    /// Selects in one step.
    pub selects: usize,
}

/// The recorded step of `cfg` and what each input of the recording is.
struct Recording {
    graph: Graph,
    inputs: Vec<Input>,
    /// (the value written, where) after the step: states, modes, accumulators.
    outputs: Vec<(Sym, Input)>,
}

/// The recording of `cfg`'s step: with its switches as run-time flags, or (`baked`)
/// as the values `cfg` gives them.
fn record(cfg: &Config, baked: bool) -> Recording {
    let mut inputs = Vec::new();
    let recorder = if baked {
        trace::record_baked
    } else {
        trace::record
    };
    let (graph, outputs) = recorder(|| {
        let mut input = |kind: Input| {
            inputs.push(kind);
            trace::input(kind.name())
        };
        // Per-variant constants: every element of every flat field, in layout order.
        let mut scalars = Vec::with_capacity(N_FLAT);
        for (field, &(_, len, _)) in FLAT_FIELDS.iter().enumerate() {
            for elem in 0..len {
                scalars.push(input(Input::Flat { field, elem }));
            }
        }
        let flat = Flat::from_scalars(&scalars);
        let veh = flat.unpack(*cfg, flat.tab_base);
        let zero = Sym::c(0.0);
        let mut s = State {
            x: [zero; N_STATE],
            modes: [zero; MAX_WS],
        };
        for (k, x) in s.x.iter_mut().enumerate() {
            if cfg.slot_active(k) {
                *x = input(Input::State(k));
            }
        }
        if cfg.wheelset == WheelsetKind::Dcw {
            for i in 0..cfg.n_ws() {
                s.modes[i] = input(Input::Mode(i));
            }
        }
        let acc: [Sym; N_ACCUM] = std::array::from_fn(|k| input(Input::Accum(k)));
        let n = input(Input::StepIndex);
        let threshold = input(Input::Threshold);
        let flags = StepFlags {
            in_window: trace::flag_input("f_in_window"),
            first: trace::flag_input("f_first"),
            last: trace::flag_input("f_last"),
        };
        let mut st = Stepper::<Sym>::new();
        st.acc = Accum::from_flat(&acc);
        st.step_at(&veh, *cfg, &mut s, n, flags, threshold);
        let mut out = Vec::new();
        for k in 0..N_STATE {
            if cfg.slot_active(k) {
                out.push((s.x[k], Input::State(k)));
            }
        }
        if cfg.wheelset == WheelsetKind::Dcw {
            for i in 0..cfg.n_ws() {
                out.push((s.modes[i], Input::Mode(i)));
            }
        }
        for (k, &a) in st.acc.to_flat().iter().enumerate() {
            out.push((a, Input::Accum(k)));
        }
        out
    });
    Recording {
        graph,
        inputs,
        outputs,
    }
}

/// A conjunction of flag literals: flag i true where bit i of `pos` is set, false
/// where bit i of `neg` is (no bits: always).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Guard {
    pos: u64,
    neg: u64,
}

impl Guard {
    const TRUE: Guard = Guard { pos: 0, neg: 0 };

    fn is_true(self) -> bool {
        self == Guard::TRUE
    }

    /// `self ∧ (flag f = v)`; `None` when that contradicts `self`.
    fn and(self, f: u32, v: bool) -> Option<Guard> {
        let bit = 1u64 << f;
        let mut g = self;
        if v {
            g.pos |= bit;
        } else {
            g.neg |= bit;
        }
        (g.pos & g.neg == 0).then_some(g)
    }

    /// The weakest conjunction implied by both (what holds when either does):
    /// the literals they share.
    fn meet(self, o: Guard) -> Guard {
        Guard {
            pos: self.pos & o.pos,
            neg: self.neg & o.neg,
        }
    }
}

/// For each node, the condition under which some output needs it (`None`: never), by
/// walking the graph backwards: an operand is needed whenever its user is; the sides
/// of a select on a flag only when the flag is (or is not) set. Where a node has several
/// users the conditions are met (a node is computed whenever any user may need it).
fn guards(g: &Graph, live: &[bool], outputs: &[Sym]) -> Vec<Option<Guard>> {
    assert!(g.flags.len() <= 64, "at most 64 flags");
    let mut need: Vec<Option<Guard>> = vec![None; g.nodes.len()];
    let add = |need: &mut Vec<Option<Guard>>, s: Sym, c: Guard| {
        let k = s.0 as usize;
        need[k] = Some(need[k].map_or(c, |o| o.meet(c)));
    };
    for &o in outputs {
        add(&mut need, o, Guard::TRUE);
    }
    for k in (0..g.nodes.len()).rev() {
        let Some(c) = need[k] else { continue };
        debug_assert!(live[k]);
        match &g.nodes[k].op {
            Op::Choose(f, x, y) => {
                if let Some(cx) = c.and(*f, true) {
                    add(&mut need, *x, cx);
                }
                if let Some(cy) = c.and(*f, false) {
                    add(&mut need, *y, cy);
                }
            }
            _ => {
                for a in g.operands(Sym(k as u32)) {
                    add(&mut need, a, c);
                }
            }
        }
    }
    need
}

/// An `f32` literal that reads back as exactly `c` (Rust's shortest round-trip form).
fn literal(c: f32) -> String {
    debug_assert!(c.is_finite(), "a non-finite constant in the model");
    let s = format!("{c:?}");
    if s.contains('.') || s.contains('e') {
        format!("{s}f")
    } else {
        format!("{s}.0f")
    }
}

/// Generates the kernel of `shape` (its switches run-time conditions) with the given
/// arithmetic.
pub fn generate(shape: Shape, arith: Arithmetic) -> Kernel {
    generate_for(Target::Shape(shape), arith)
}

/// Generates the kernel of `target` with the given arithmetic.
pub fn generate_for(target: Target, arith: Arithmetic) -> Kernel {
    let (config, baked) = match target {
        Target::Shape(shape) => (shape.config(true), false),
        Target::Config(cfg) => (cfg, true),
    };
    let cfg = &config;
    let rec = record(cfg, baked);
    let g = &rec.graph;
    let input_of = |s: Sym| match g.nodes[s.0 as usize].op {
        Op::Input(i) => Some(rec.inputs[i as usize]),
        _ => None,
    };
    // What the step changes (a value written back unchanged is neither read nor stored).
    let changed: Vec<(Sym, Input)> = rec
        .outputs
        .iter()
        .copied()
        .filter(|&(s, dest)| input_of(s) != Some(dest))
        .collect();
    let out_syms: Vec<Sym> = changed.iter().map(|(s, _)| *s).collect();
    let live = g.live(&out_syms);
    let (flops, selects) = g.op_counts(&live);
    // How each node is referred to.
    let name = |s: Sym| -> String {
        match &g.nodes[s.0 as usize].op {
            Op::Input(i) => rec.inputs[*i as usize].name(),
            Op::Const(c) => literal(*c),
            _ => format!("t{}", s.0),
        }
    };
    let mut used = vec![false; rec.inputs.len()];
    for (k, n) in g.nodes.iter().enumerate() {
        if let (true, Op::Input(i)) = (live[k], &n.op) {
            used[*i as usize] = true;
        }
    }
    // When each node is needed: a conjunction of flag literals (guards), so that work
    // a switched-off term or an untaken step branch would do is skipped at run time.
    let guards = guards(g, &live, &out_syms);
    let cond = |c: Guard| -> String {
        let mut parts = Vec::new();
        for (i, f) in g.flags.iter().enumerate() {
            if c.pos & (1 << i) != 0 {
                parts.push(f.clone());
            }
            if c.neg & (1 << i) != 0 {
                parts.push(format!("!{f}"));
            }
        }
        parts.join(" && ")
    };
    // The step: one statement per live operation; guarded ones assign a var declared
    // at the top of the step, inside an `if` on their guard.
    let mut step = String::new();
    let mut decls = String::new();
    let mut scope = u32::MAX;
    let mut open: Option<Guard> = None;
    for (k, node) in g.nodes.iter().enumerate() {
        if !live[k] || matches!(node.op, Op::Input(_) | Op::Const(_)) {
            continue;
        }
        let guard = guards[k].expect("a live node has a guard");
        if open != Some(guard) {
            if open.is_some_and(|o| !o.is_true()) {
                let _ = writeln!(step, "        }}");
            }
            if !guard.is_true() {
                let _ = writeln!(step, "        if ({}) {{", cond(guard));
            }
            open = Some(guard);
            scope = u32::MAX;
        }
        let indent = if guard.is_true() {
            "        "
        } else {
            "            "
        };
        if node.scope != scope {
            scope = node.scope;
            let label = &g.scopes[scope as usize];
            if !label.is_empty() {
                let _ = writeln!(step, "{indent}// {label}");
            }
        }
        let n = |s: &Sym| name(*s);
        let expr = match &node.op {
            Op::Add(a, b) => format!("add({}, {})", n(a), n(b)),
            Op::Sub(a, b) => format!("sub({}, {})", n(a), n(b)),
            Op::Mul(a, b) => format!("mul({}, {})", n(a), n(b)),
            Op::Div(a, b) => format!("div({}, {})", n(a), n(b)),
            Op::Sqrt(a) => format!("sqrt_q({})", n(a)),
            Op::Neg(a) => format!("-({})", n(a)),
            Op::SelectLt(a, b, x, y) => format!("select({}, {}, {} < {})", n(y), n(x), n(a), n(b)),
            Op::Choose(f, x, y) => format!("select({}, {}, {})", n(y), n(x), g.flags[*f as usize]),
            Op::Floor(a) => format!("floor({})", n(a)),
            Op::Gather { base, row, col } => format!(
                "tables[u32({}) + u32({}) * {}u + {col}u]",
                n(base),
                n(row),
                crate::physics::contact_table::STRIDE
            ),
            Op::Input(_) | Op::Const(_) => unreachable!(),
        };
        if guard.is_true() {
            let _ = writeln!(step, "{indent}let t{k} = {expr};");
        } else {
            let _ = writeln!(decls, "        var t{k}: f32;");
            let _ = writeln!(step, "{indent}t{k} = {expr};");
        }
    }
    if open.is_some_and(|o| !o.is_true()) {
        let _ = writeln!(step, "        }}");
    }
    let mut step = if decls.is_empty() {
        step
    } else {
        format!("        // values computed only under a condition (set in the `if` blocks below)\n{decls}{step}")
    };
    // Loop-carried values written back at the end of the step.
    let mut carried: Vec<Input> = Vec::new();
    let _ = writeln!(step, "        // the step's results");
    for &(s, dest) in &changed {
        let _ = writeln!(step, "        {} = {};", dest.name(), name(s));
        carried.push(dest);
    }
    // Loads before the loop: constants as lets, carried values as vars.
    let mut load = String::new();
    if !baked {
        let _ = writeln!(
            load,
            "    // the configuration's switches (Uniforms.switches, physics::vehicle::SWITCHES)"
        );
    }
    for f in &g.flags {
        if let Some(name) = f.strip_prefix("s_") {
            let bit = SWITCHES
                .iter()
                .position(|s| *s == name)
                .expect("a known switch");
            let _ = writeln!(load, "    let {f} = (U.switches & {}u) != 0u;", 1u32 << bit);
        }
    }
    let _ = writeln!(
        load,
        "    // per-variant constants the step reads (engine::layout::Flat)"
    );
    for (i, &inp) in rec.inputs.iter().enumerate() {
        if let Input::Flat { field, elem } = inp {
            if used[i] {
                let (fname, len, _) = FLAT_FIELDS[field];
                let at = if len == 1 {
                    String::new()
                } else {
                    format!("[{elem}]")
                };
                let _ = writeln!(load, "    let {} = vehicles[vid].{fname}{at};", inp.name());
            }
        }
    }
    let _ = writeln!(
        load,
        "    // states, clutch modes and accumulators the step carries: this group's\n    // structures of arrays in the job's buffers (Uniforms.base)\n    let sb = U.base * {N_STATE}u;\n    let mb = U.base * {MAX_WS}u;\n    let ab = U.base * {N_ACCUM}u;"
    );
    let buffer = |inp: Input| match inp {
        Input::State(k) => format!("state[sb + {k}u * n + tid]"),
        Input::Mode(i) => format!("modes[mb + {i}u * n + tid]"),
        Input::Accum(k) => format!("accum[ab + {k}u * n + tid]"),
        _ => unreachable!(),
    };
    let acc_names = accum_names();
    for (i, &inp) in rec.inputs.iter().enumerate() {
        if !matches!(inp, Input::State(_) | Input::Mode(_) | Input::Accum(_)) {
            continue;
        }
        let read = used[i];
        let written = carried.contains(&inp);
        if !(read || written) {
            continue;
        }
        let what = match inp {
            Input::State(k) => Config::state_name(k).0,
            Input::Mode(i) => format!("ws{}.clutch_mode", i + 1),
            Input::Accum(k) => acc_names[k].0.clone(),
            _ => unreachable!(),
        };
        let kw = if written { "var" } else { "let" };
        let _ = writeln!(
            load,
            "    {kw} {}: f32 = {}; // {what}",
            inp.name(),
            buffer(inp)
        );
    }
    let mut store = String::new();
    let _ = writeln!(store, "    // the carried values back");
    for inp in &carried {
        let _ = writeln!(store, "    {} = {};", buffer(*inp), inp.name());
    }
    // Divergence test (engine::within_bounds): every state finite, every wheelset's
    // |y| within solver.max_lateral.
    let max_lateral = FLAT_FIELDS
        .iter()
        .position(|f| f.0 == "max_lateral")
        .expect("max_lateral in the layout");
    let bound = Input::Flat {
        field: max_lateral,
        elem: 0,
    }
    .name();
    let mut terms: Vec<String> = (0..N_STATE)
        .filter(|&k| cfg.slot_active(k))
        .map(|k| format!("finite(x{k})"))
        .collect();
    for i in 0..cfg.n_ws() {
        let y = format!("x{}", i * WS_STRIDE + ws::Y);
        terms.push(format!("(select({y}, -{y}, {y} < 0.0f) <= {bound})"));
    }
    let bounds = format!(
        "// engine::within_bounds\n        let ok = {};",
        terms.join("\n            && ")
    );
    if !load.contains(&format!("let {bound} ")) {
        // The step may not read the bound itself.
        let (fname, _, _) = FLAT_FIELDS[max_lateral];
        let _ = writeln!(load, "    let {bound} = vehicles[vid].{fname};");
    }
    // Structs from the layout description.
    let mut structs = String::new();
    let _ = writeln!(
        structs,
        "// engine::layout::FLAT_FIELDS: the per-variant constants of one variant."
    );
    let _ = writeln!(structs, "struct GpuVehicle {{");
    for &(fname, len, _) in FLAT_FIELDS {
        if len == 1 {
            let _ = writeln!(structs, "    {fname}: f32,");
        } else {
            let _ = writeln!(structs, "    {fname}: array<f32, {len}>,");
        }
    }
    let _ = writeln!(structs, "}}");
    let _ = writeln!(structs, "// engine::layout::UNIFORM_FIELDS");
    let _ = writeln!(structs, "struct Uniforms {{");
    for &(fname, ty, _) in UNIFORM_FIELDS {
        let _ = writeln!(structs, "    {fname}: {ty},");
    }
    let _ = writeln!(structs, "}}");
    let header = format!(
        "// Generated by railsweep {} (engine::kernel) for the {target}: {flops} arithmetic operations and {selects} selects per step{}.\n",
        env!("CARGO_PKG_VERSION"),
        if baked { "" } else { " with every switch on" },
    );
    let fence = match arith {
        Arithmetic::Exact => FENCE_EXACT,
        Arithmetic::Fast => FENCE_FAST,
    };
    let body = FRAME
        .replace("// @generate structs\n", &structs)
        .replace("    // @generate load\n", &load)
        .replace("        // @generate step\n", &step)
        .replace("// @generate bounds", &bounds)
        .replace("    // @generate store\n", &store);
    Kernel {
        target,
        source: format!("{header}{fence}\n{body}"),
        flops,
        selects,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::consistency::{random_batch, SplitMix64};
    use crate::engine::Run;
    use crate::physics::Vehicle;

    /// The recording, evaluated by its own interpreter ([`Graph::eval`]) for a variant's
    /// constants and a random state, gives the bits of the CPU's `f32` step, for every
    /// shape of a random batch and every combination of the step flags, both the shape's
    /// recording (switches as run-time flags) and the one baked for the variant's
    /// configuration: the recording is the CPU's computation.
    #[test]
    fn the_recorded_step_is_the_cpu_step_bit_for_bit() {
        let mut rng = SplitMix64(0x7ACE);
        let mut shapes = std::collections::HashSet::new();
        for p in random_batch(3, 120) {
            let veh = Vehicle::<f32>::from_params(&p).unwrap();
            let cfg = veh.config;
            // The recording of the shape (the switches are run-time conditions in it)
            // and the one baked for this configuration.
            let shape_rec = record(&Shape::of(&cfg).config(true), false);
            let baked_rec = record(&cfg, true);
            assert!(
                baked_rec.graph.flags.iter().all(|f| f.starts_with("f_")),
                "{cfg:?}: a baked recording tests no switch: {:?}",
                baked_rec.graph.flags
            );
            shapes.insert(cfg);
            let flat: Vec<f32> = {
                let f = crate::engine::layout::GpuVehicle::pack(&veh);
                bytemuck::cast_slice(std::slice::from_ref(&f)).to_vec()
            };
            let mut s = State::<f32>::zero();
            for k in 0..N_STATE {
                if cfg.slot_active(k) {
                    s.x[k] = rng.uniform(-0.004, 0.004) as f32;
                }
            }
            if cfg.wheelset == WheelsetKind::Dcw {
                for i in 0..cfg.n_ws() {
                    s.modes[i] = [0.0, 1.0, -1.0][(rng.next_u64() % 3) as usize];
                }
            }
            let acc0: [f32; N_ACCUM] = std::array::from_fn(|_| rng.uniform(0.0, 0.01) as f32);
            for (rec, n, flags) in [&shape_rec, &baked_rec].into_iter().flat_map(|rec| {
                [
                    (7u32, [true, false, false]),
                    (8, [false, true, false]),
                    (9, [true, false, true]),
                    (10, [false, true, true]),
                ]
                .map(|(n, f)| (rec, n, f))
            }) {
                let run = Run::new(1000, 0.003, 0.005);
                let mut cpu = Stepper::<f32>::new();
                cpu.acc = Accum::from_flat(&acc0);
                let mut sc = s;
                let f = StepFlags {
                    in_window: flags[0],
                    first: flags[1],
                    last: flags[2],
                };
                cpu.step_at(&veh, cfg, &mut sc, n as f32, f, run.threshold);
                let inputs: Vec<f32> = rec
                    .inputs
                    .iter()
                    .map(|i| match *i {
                        Input::Flat { field, elem } => flat[FLAT_FIELDS[field].2 / 4 + elem],
                        Input::State(k) => s.x[k],
                        Input::Mode(i) => s.modes[i],
                        Input::Accum(k) => acc0[k],
                        Input::StepIndex => n as f32,
                        Input::Threshold => run.threshold,
                    })
                    .collect();
                let bits = cfg.switch_bits();
                let flag_values: Vec<bool> = rec
                    .graph
                    .flags
                    .iter()
                    .map(|f| match f.as_str() {
                        "f_in_window" => flags[0],
                        "f_first" => flags[1],
                        "f_last" => flags[2],
                        s => {
                            let name = s.strip_prefix("s_").expect("a switch");
                            let bit = SWITCHES.iter().position(|x| *x == name).unwrap();
                            bits & (1 << bit) != 0
                        }
                    })
                    .collect();
                let v = rec.graph.eval_with_tables(
                    &inputs,
                    &flag_values,
                    &veh.contact.table.data().f32s,
                );
                let acc = cpu.acc.to_flat();
                for &(sym, dest) in &rec.outputs {
                    let want = match dest {
                        Input::State(k) => sc.x[k],
                        Input::Mode(i) => sc.modes[i],
                        Input::Accum(k) => acc[k],
                        _ => unreachable!(),
                    };
                    let got = v[sym.0 as usize];
                    assert_eq!(
                        got.to_bits(),
                        want.to_bits(),
                        "{cfg:?}: {dest:?} recorded {got} vs CPU {want} (flags {flags:?})"
                    );
                }
            }
        }
        assert!(shapes.len() > 20, "{} configurations", shapes.len());
    }

    /// A baked kernel leaves out what its switches turn off: with every switch off it
    /// has fewer operations than its shape's kernel, with every switch on no more, and
    /// it reads no switch from the uniforms.
    #[test]
    fn a_baked_kernel_holds_only_its_configurations_terms() {
        for shape in Shape::all() {
            let k = generate(shape, Arithmetic::Exact);
            let on = generate_for(Target::Config(shape.config(true)), Arithmetic::Exact);
            let off = generate_for(Target::Config(shape.config(false)), Arithmetic::Exact);
            assert!(k.source.contains("U.switches"), "{shape}");
            for b in [&on, &off] {
                assert!(!b.source.contains("U.switches"), "{}", b.target);
                assert!(
                    b.flops <= k.flops,
                    "{}: {} > {}",
                    b.target,
                    b.flops,
                    k.flops
                );
            }
            assert!(
                off.flops < on.flops,
                "{shape}: {} vs {}",
                off.flops,
                on.flops
            );
        }
    }

    /// No switch is baked into a kernel: recording a shape with every switch off gives
    /// the same kernel as with every switch on.
    #[test]
    fn the_switches_are_run_time_conditions() {
        for shape in Shape::all() {
            let on = record(&shape.config(true), false);
            let off = record(&shape.config(false), false);
            assert_eq!(on.graph, off.graph, "{shape}");
            assert!(on.graph.flags.len() >= 8, "{shape}: {:?}", on.graph.flags);
        }
    }
}
