//! A recording scalar: running the generic model over [`Sym`] writes down every
//! floating-point operation it performs, in the order Rust performs it, as a graph
//! of single operations (`engine::kernel` turns it into straight-line WGSL).
//!
//! This is how the GPU kernel is made from the Rust model instead of being kept in
//! step with it by hand (issue 8): the same generic code ([`super::Stepper::step_at`])
//! that the CPU back end runs in `f32` runs once over `Sym` for one vehicle shape, and
//! each `+ − × ÷ √`, negation and select becomes one node. Because the CPU runs the
//! very same sequence of IEEE `f32` operations, a kernel that performs each node's
//! operation once, correctly rounded and unfused (the rounding fence), gives the same
//! bits.
//!
//! What is exact here:
//! * constants are `f32` values (`R::c(x)` rounds `x` to `f32` as the CPU does);
//! * an operation whose operands are both constants is computed here, in `f32`, as
//!   the CPU computes it at run time (the same correctly rounded result), and recorded
//!   as a constant;
//! * no other simplification is made (`x · 0`, `x + 0`, `x − x` are kept: they differ
//!   from their "simplified" forms for infinities, NaN and signed zeros);
//! * [`Real::choose`] on a run-time flag records both sides and a select between them
//!   (a select does not round).
//!
//! Scopes ([`Real::scope`], e.g. `contact::creepages`) name the Rust function a node
//! comes from, so that the generated code can say where each block comes from.

use crate::physics::real::Real;
use std::cell::RefCell;
use std::fmt;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A value of the recorded computation: the index of its node.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Sym(pub u32);

impl fmt::Debug for Sym {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "v{}", self.0)
    }
}

/// A run-time condition of a step (see [`Real::Flag`]): one of the kernel's names, or a
/// condition known when tracing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Flag {
    /// Known when tracing.
    Known(bool),
    /// The kernel's run-time condition of this index in [`Graph::flags`].
    Input(u32),
}

/// One recorded operation.
#[derive(Clone, Debug, PartialEq)]
pub enum Op {
    /// A named input (a state, a per-variant constant, a uniform): index into
    /// [`Graph::inputs`].
    Input(u32),
    /// An `f32` constant.
    Const(f32),
    /// a + b.
    Add(Sym, Sym),
    /// a − b.
    Sub(Sym, Sym),
    /// a · b.
    Mul(Sym, Sym),
    /// a / b.
    Div(Sym, Sym),
    /// −a (exact).
    Neg(Sym),
    /// √a, correctly rounded.
    Sqrt(Sym),
    /// `if a < b { x } else { y }` ([`Real::select_lt`]).
    SelectLt(Sym, Sym, Sym, Sym),
    /// `if flag { x } else { y }` for a run-time flag (index into [`Graph::flags`]).
    Choose(u32, Sym, Sym),
    /// ⌊a⌋ (exact).
    Floor(Sym),
    /// Element `col` of row `row` of the contact table that starts at word `base` of the
    /// kernel's table buffer ([`Real::gather`]; `base` is the variant's table offset, a
    /// whole number): `tables[base + row · STRIDE + col]`.
    Gather {
        /// The table's first word (a per-variant input).
        base: Sym,
        /// The row (a whole number, clamped by the model).
        row: Sym,
        /// The column.
        col: u32,
    },
}

/// A recorded node: the operation and the scope it was recorded in.
#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    /// What it computes.
    pub op: Op,
    /// Index into [`Graph::scopes`].
    pub scope: u32,
}

/// The recording.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Graph {
    /// Every node, in the order the operations were performed.
    pub nodes: Vec<Node>,
    /// Input names, by index.
    pub inputs: Vec<String>,
    /// Run-time flag names, by index.
    pub flags: Vec<String>,
    /// Scope names, by index (index 0: the top level).
    pub scopes: Vec<String>,
    /// The configuration's switches are known values of the recording (a kernel baked
    /// for one configuration, [`record_baked`]), not run-time flags.
    pub baked: bool,
    current: u32,
    stack: Vec<u32>,
}

thread_local! {
    static GRAPH: RefCell<Option<Graph>> = const { RefCell::new(None) };
}

fn with<T>(f: impl FnOnce(&mut Graph) -> T) -> T {
    GRAPH.with(|g| {
        let mut g = g.borrow_mut();
        let g = g
            .as_mut()
            .expect("a Sym operation outside trace::record (no recording is running)");
        f(g)
    })
}

fn push(op: Op) -> Sym {
    with(|g| {
        let id = g.nodes.len() as u32;
        g.nodes.push(Node {
            op,
            scope: g.current,
        });
        Sym(id)
    })
}

fn constant(s: Sym) -> Option<f32> {
    with(|g| match g.nodes[s.0 as usize].op {
        Op::Const(c) => Some(c),
        _ => None,
    })
}

/// Runs `f` with a fresh recording and returns what it recorded with `f`'s result.
/// Recordings do not nest.
pub fn record<T>(f: impl FnOnce() -> T) -> (Graph, T) {
    record_as(false, f)
}

/// [`record`] with the configuration's switches taken as the known values the model
/// passes to [`Real::switch`]: the recording of one configuration, in which a
/// switched-off term is not recorded at all (a kernel baked for that configuration).
pub fn record_baked<T>(f: impl FnOnce() -> T) -> (Graph, T) {
    record_as(true, f)
}

fn record_as<T>(baked: bool, f: impl FnOnce() -> T) -> (Graph, T) {
    GRAPH.with(|g| {
        let mut g = g.borrow_mut();
        assert!(g.is_none(), "trace::record does not nest");
        *g = Some(Graph {
            scopes: vec![String::new()],
            baked,
            ..Default::default()
        });
    });
    // Take the recording back even if `f` panics, so the next recording can start.
    struct Reset;
    impl Drop for Reset {
        fn drop(&mut self) {
            GRAPH.with(|g| {
                if std::thread::panicking() {
                    *g.borrow_mut() = None;
                }
            });
        }
    }
    let reset = Reset;
    let out = f();
    std::mem::forget(reset);
    let graph = GRAPH.with(|g| g.borrow_mut().take().expect("the recording"));
    (graph, out)
}

/// A named input of the recording (a state, a constant, a uniform).
pub fn input(name: impl Into<String>) -> Sym {
    let name = name.into();
    let i = with(|g| {
        g.inputs.push(name);
        g.inputs.len() as u32 - 1
    });
    push(Op::Input(i))
}

/// A named run-time flag of the recording (the same flag for the same name).
pub fn flag_input(name: impl Into<String>) -> Flag {
    let name = name.into();
    Flag::Input(with(|g| match g.flags.iter().position(|f| *f == name) {
        Some(i) => i as u32,
        None => {
            g.flags.push(name);
            g.flags.len() as u32 - 1
        }
    }))
}

/// Enters the scope `name` (a Rust function, e.g. `contact::creepages`) for the nodes
/// recorded until the returned guard drops ([`Real::scope`] of [`Sym`]).
pub fn scope(name: &'static str) -> ScopeGuard {
    with(|g| {
        let i = match g.scopes.iter().position(|s| s == name) {
            Some(i) => i as u32,
            None => {
                g.scopes.push(name.to_string());
                g.scopes.len() as u32 - 1
            }
        };
        g.stack.push(g.current);
        g.current = i;
    });
    ScopeGuard(())
}

/// The guard of [`scope`]: leaves the scope when dropped.
#[must_use = "the scope ends when this guard drops"]
pub struct ScopeGuard(());

impl Drop for ScopeGuard {
    fn drop(&mut self) {
        with(|g| g.current = g.stack.pop().unwrap_or(0));
    }
}

macro_rules! binary {
    ($tr:ident, $f:ident, $op:ident, $rust:tt) => {
        impl $tr for Sym {
            type Output = Sym;
            fn $f(self, o: Sym) -> Sym {
                match (constant(self), constant(o)) {
                    // What the CPU computes at run time, the same correctly rounded f32.
                    (Some(a), Some(b)) => push(Op::Const(a $rust b)),
                    _ => push(Op::$op(self, o)),
                }
            }
        }
    };
}
binary!(Add, add, Add, +);
binary!(Sub, sub, Sub, -);
binary!(Mul, mul, Mul, *);
binary!(Div, div, Div, /);

impl Neg for Sym {
    type Output = Sym;
    fn neg(self) -> Sym {
        match constant(self) {
            Some(a) => push(Op::Const(-a)),
            None => push(Op::Neg(self)),
        }
    }
}

impl Real for Sym {
    fn c(x: f64) -> Self {
        push(Op::Const(x as f32))
    }
    /// Not a number: the recorded computation has no value here.
    fn to_f64(self) -> f64 {
        f64::NAN
    }
    fn sqrt(self) -> Self {
        match constant(self) {
            Some(a) => push(Op::Const(a.sqrt())),
            None => push(Op::Sqrt(self)),
        }
    }
    fn select_lt(a: Self, b: Self, x: Self, y: Self) -> Self {
        match (constant(a), constant(b)) {
            (Some(p), Some(q)) => {
                if p < q {
                    x
                } else {
                    y
                }
            }
            _ => push(Op::SelectLt(a, b, x, y)),
        }
    }
    /// The divergence check is not traced (the kernel writes it from the shape).
    fn is_finite(self) -> bool {
        true
    }
    fn floor(self) -> Self {
        match constant(self) {
            Some(a) => push(Op::Const(a.floor())),
            None => push(Op::Floor(self)),
        }
    }
    /// The variant's table offset in the kernel's table buffer.
    type Table = Sym;
    /// Not available: the recording's table is the variant's offset input
    /// (`engine::kernel` unpacks the flat constants with it).
    fn table_of(_t: crate::physics::contact_table::TableRef) -> Sym {
        panic!("a recording reads its table through the variant's tab_base input")
    }
    fn gather(base: Sym, row: Sym, col: usize) -> Sym {
        push(Op::Gather {
            base,
            row,
            col: col as u32,
        })
    }
    type Scope = ScopeGuard;
    fn scope(name: &'static str) -> ScopeGuard {
        scope(name)
    }
    type Flag = Flag;
    fn flag(b: bool) -> Flag {
        Flag::Known(b)
    }
    fn known(f: Flag) -> Option<bool> {
        match f {
            Flag::Known(b) => Some(b),
            Flag::Input(_) => None,
        }
    }
    fn select_flag(f: Flag, x: Self, y: Self) -> Self {
        match f {
            Flag::Known(b) => {
                if b {
                    x
                } else {
                    y
                }
            }
            Flag::Input(_) if x == y => x,
            Flag::Input(i) => push(Op::Choose(i, x, y)),
        }
    }
    /// Every switch of the configuration is a run-time condition of the kernel, or,
    /// in a baked recording ([`record_baked`]), the value `on` it has.
    fn switch(name: &'static str, on: bool) -> Flag {
        if with(|g| g.baked) {
            Flag::Known(on)
        } else {
            flag_input(format!("s_{name}"))
        }
    }
}

impl Graph {
    /// The operands of node `s`.
    pub fn operands(&self, s: Sym) -> Vec<Sym> {
        match &self.nodes[s.0 as usize].op {
            Op::Input(_) | Op::Const(_) => vec![],
            Op::Add(a, b) | Op::Sub(a, b) | Op::Mul(a, b) | Op::Div(a, b) => vec![*a, *b],
            Op::Neg(a) | Op::Sqrt(a) | Op::Floor(a) => vec![*a],
            Op::Gather { base, row, .. } => vec![*base, *row],
            Op::SelectLt(a, b, x, y) => vec![*a, *b, *x, *y],
            Op::Choose(_, x, y) => vec![*x, *y],
        }
    }

    /// Which nodes the `outputs` depend on (dead nodes are not emitted).
    pub fn live(&self, outputs: &[Sym]) -> Vec<bool> {
        let mut live = vec![false; self.nodes.len()];
        let mut stack: Vec<Sym> = outputs.to_vec();
        while let Some(s) = stack.pop() {
            if !std::mem::replace(&mut live[s.0 as usize], true) {
                stack.extend(self.operands(s));
            }
        }
        live
    }

    /// Counts of the arithmetic operations among the live nodes: (+ − × ÷ √, selects).
    pub fn op_counts(&self, live: &[bool]) -> (usize, usize) {
        let mut arith = 0;
        let mut selects = 0;
        for (n, l) in self.nodes.iter().zip(live) {
            if !*l {
                continue;
            }
            match n.op {
                Op::Add(..) | Op::Sub(..) | Op::Mul(..) | Op::Div(..) | Op::Sqrt(_) => arith += 1,
                Op::SelectLt(..) | Op::Choose(..) => selects += 1,
                _ => {}
            }
        }
        (arith, selects)
    }

    /// Evaluates the recording in `f32` for the inputs `inputs` (by index) and flags
    /// `flags`: an independent interpreter of the graph, for tests.
    pub fn eval(&self, inputs: &[f32], flags: &[bool]) -> Vec<f32> {
        self.eval_with_tables(inputs, flags, &[])
    }

    /// [`Graph::eval`] with the kernel's table buffer `tables`.
    pub fn eval_with_tables(&self, inputs: &[f32], flags: &[bool], tables: &[f32]) -> Vec<f32> {
        let mut v = vec![0.0f32; self.nodes.len()];
        for (k, n) in self.nodes.iter().enumerate() {
            let g = |s: &Sym| v[s.0 as usize];
            v[k] = match &n.op {
                Op::Input(i) => inputs[*i as usize],
                Op::Const(c) => *c,
                Op::Add(a, b) => g(a) + g(b),
                Op::Sub(a, b) => g(a) - g(b),
                Op::Mul(a, b) => g(a) * g(b),
                Op::Div(a, b) => g(a) / g(b),
                Op::Neg(a) => -g(a),
                Op::Sqrt(a) => g(a).sqrt(),
                Op::SelectLt(a, b, x, y) => {
                    if g(a) < g(b) {
                        g(x)
                    } else {
                        g(y)
                    }
                }
                Op::Choose(f, x, y) => {
                    if flags[*f as usize] {
                        g(x)
                    } else {
                        g(y)
                    }
                }
                Op::Floor(a) => g(a).floor(),
                Op::Gather { base, row, col } => {
                    let at = g(base) as usize
                        + g(row) as usize * crate::physics::contact_table::STRIDE
                        + *col as usize;
                    tables[at]
                }
            };
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_operations_in_order_and_folds_constants_exactly() {
        let (g, out) = record(|| {
            let x = input("x");
            let third = Sym::c(1.0) / Sym::c(3.0);
            let _s = Sym::scope("test::scope");
            x * third + x.sqrt()
        });
        assert_eq!(g.inputs, ["x"]);
        let third = g
            .nodes
            .iter()
            .find_map(|n| match n.op {
                Op::Const(c) if c > 0.3 && c < 0.4 => Some(c),
                _ => None,
            })
            .unwrap();
        assert_eq!(third.to_bits(), (1.0f32 / 3.0).to_bits());
        assert!(matches!(g.nodes[out.0 as usize].op, Op::Add(_, _)));
        assert_eq!(
            g.scopes[g.nodes[out.0 as usize].scope as usize],
            "test::scope"
        );
        let v = g.eval(&[2.0], &[]);
        assert_eq!(v[out.0 as usize], 2.0 * (1.0f32 / 3.0) + 2.0f32.sqrt());
    }

    #[test]
    fn choose_on_a_run_time_flag_records_both_sides() {
        let (g, out) = record(|| {
            let f = flag_input("f_first");
            let x = input("x");
            crate::choose!(Sym, f, x * x, x)
        });
        assert!(matches!(g.nodes[out.0 as usize].op, Op::Choose(0, _, _)));
        assert_eq!(g.eval(&[3.0], &[true])[out.0 as usize], 9.0);
        assert_eq!(g.eval(&[3.0], &[false])[out.0 as usize], 3.0);
    }

    /// Constant folding must give what the CPU computes at run time: each operation on
    /// two recorded constants (and √, −, select_lt of constants) against the f32
    /// operation, on values where a wrong operator or operand order shows (found by the
    /// mutation run: no constant-constant subtraction occurs in today's step, so the
    /// step's own test could not see a wrong fold).
    #[test]
    fn constant_folding_is_the_f32_operation() {
        let (a, b) = (1.7f32, -0.3f32);
        let (g, outs) = record(|| {
            let (x, y) = (Sym::c(a as f64), Sym::c(b as f64));
            [
                x + y,
                x - y,
                y - x,
                x * y,
                x / y,
                y / x,
                x.sqrt(),
                -y,
                Sym::select_lt(x, y, x, y),
                Sym::select_lt(y, x, x, y),
            ]
        });
        let want = [
            a + b,
            a - b,
            b - a,
            a * b,
            a / b,
            b / a,
            a.sqrt(),
            -b,
            if a < b { a } else { b },
            if b < a { a } else { b },
        ];
        for (i, (o, w)) in outs.iter().zip(want).enumerate() {
            match g.nodes[o.0 as usize].op {
                Op::Const(c) => assert_eq!(c.to_bits(), w.to_bits(), "operation {i}"),
                ref op => panic!("operation {i} not folded: {op:?}"),
            }
        }
    }
}
