//! Back ends for the conformance suite. The GPU one is opened once per test binary.
//! Without an adapter the GPU tests say loudly that they skipped, unless
//! RAILSWEEP_REQUIRE_GPU is set, in which case they fail.

use railsweep::engine::cpu::CpuBackend;
use railsweep::engine::gpu::{acquire, AdapterChoice, Arithmetic, Bake, GpuBackend};
use railsweep::engine::Backend;
use std::io::Write;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, Once, OnceLock};

static GPU: OnceLock<Option<Mutex<GpuBackend>>> = OnceLock::new();
static SKIPPED: AtomicUsize = AtomicUsize::new(0);
static SUMMARY: Once = Once::new();

/// Printed when the test binary exits, right under libtest's own summary line.
extern "C" fn skip_summary() {
    let n = SKIPPED.load(Ordering::SeqCst);
    if n > 0 {
        let _ = writeln!(
            std::io::stderr(),
            "SKIPPED: {n} GPU tests did not run (no GPU adapter; install mesa-vulkan-drivers for lavapipe, or set RAILSWEEP_REQUIRE_GPU=1 to make this a failure)"
        );
    }
}

/// Records a skipped GPU test: a line on the real stderr (not the captured test output,
/// so it shows in the test log) and a count printed at exit after the summary.
pub(crate) fn skipped(test: &str) {
    SKIPPED.fetch_add(1, Ordering::SeqCst);
    SUMMARY.call_once(|| {
        // SAFETY: registering a plain extern "C" function with no preconditions.
        unsafe {
            libc::atexit(skip_summary);
        }
    });
    let _ = writeln!(
        std::io::stderr(),
        "SKIPPED {test}: no GPU adapter found (install mesa-vulkan-drivers for lavapipe; set RAILSWEEP_REQUIRE_GPU=1 to make this a failure)"
    );
}

/// Runs `f` with the shared GPU back end (exact arithmetic), or skips/fails without one.
pub fn with_gpu(test: &str, f: impl FnOnce(&mut GpuBackend)) {
    let gpu = GPU.get_or_init(|| {
        let ctx = acquire(AdapterChoice::Any).expect("querying adapters")?;
        let mut g = GpuBackend::new(ctx, Arithmetic::Exact).expect("building the GPU pipeline");
        // The suite runs the shape kernels, whatever ran before; the kernels baked for
        // one configuration, and the tiering that picks them, have tests of their own
        // (conformance.rs), which set `bake` and put it back.
        g.bake = Bake::Never;
        Some(Mutex::new(g))
    });
    match gpu {
        Some(m) => {
            let mut g = m.lock().unwrap_or_else(|e| e.into_inner());
            f(&mut g)
        }
        None => {
            if std::env::var_os("RAILSWEEP_REQUIRE_GPU").is_some() {
                panic!("{test}: RAILSWEEP_REQUIRE_GPU is set but no GPU adapter was found (install mesa-vulkan-drivers)");
            }
            skipped(test);
        }
    }
}

/// Runs `f` with the CPU back end (lanes of 8, as users run it).
pub fn with_cpu(_test: &str, f: impl FnOnce(&mut CpuBackend)) {
    f(&mut CpuBackend::default())
}

/// Runs `f` with the CPU back end's scalar reference path.
pub fn with_cpu_scalar(_test: &str, f: impl FnOnce(&mut CpuBackend)) {
    f(&mut CpuBackend { scalar: true })
}

/// Both, for tests that compare them.
pub fn with_both(test: &str, f: impl FnOnce(&mut dyn Backend, &mut dyn Backend)) {
    with_gpu(test, |g| f(&mut CpuBackend::default(), g));
}

/// Regression (issue 9: the wheel-load transfer ran the curving bench 8 times slower,
/// 2.2e6 against 2.6e7 variant-steps/s, and the profile lookup 3 times): a closure
/// (`|load| ...`, `std::array::from_fn(|j| ...)`) on the step's path is not inlined
/// into the CPU lanes' `#[target_feature]` functions, so its vector arithmetic is
/// compiled without AVX and each `_mm256_*` intrinsic becomes a call (`perf` showed them
/// as the top symbols). None may exist in the binary: every vector operation of the
/// step is inlined. (`_mm256_set1_ps`, a constant's broadcast, stays out of line in cold
/// code; 0.2 % of the curving bench.)
#[test]
#[cfg(target_arch = "x86_64")]
fn cpu_lanes_compile_no_vector_intrinsic_out_of_line() {
    let bin = env!("CARGO_BIN_EXE_railsweep");
    let out = std::process::Command::new("nm")
        .args(["-C", bin])
        .output()
        .expect("running nm (binutils, which the Rust linker on Linux needs)");
    assert!(out.status.success(), "nm failed on {bin}");
    let symbols = String::from_utf8_lossy(&out.stdout);
    let outlined: Vec<&str> = symbols
        .lines()
        .filter(|l| l.contains("core_arch::x86::avx") && !l.contains("set1_p"))
        .collect();
    assert!(
        outlined.is_empty(),
        "vector intrinsics compiled as functions (a closure on the lanes' path?):\n{}",
        outlined.join("\n")
    );
}
