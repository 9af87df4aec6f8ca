//! Back ends for the conformance suite. The GPU one is opened once per test binary.
//! Without an adapter the GPU tests say loudly that they skipped, unless
//! RAILSWEEP_REQUIRE_GPU is set, in which case they fail.

use railsweep::engine::cpu::CpuBackend;
use railsweep::engine::gpu::{acquire, AdapterChoice, Arithmetic, GpuBackend};
use railsweep::engine::Backend;
use std::sync::{Mutex, OnceLock};

static GPU: OnceLock<Option<Mutex<GpuBackend>>> = OnceLock::new();

/// Runs `f` with the shared GPU back end (exact arithmetic), or skips/fails without one.
pub fn with_gpu(test: &str, f: impl FnOnce(&mut GpuBackend)) {
    let gpu = GPU.get_or_init(|| {
        let ctx = acquire(AdapterChoice::Any).expect("querying adapters")?;
        Some(Mutex::new(
            GpuBackend::new(ctx, Arithmetic::Exact).expect("building the GPU pipeline"),
        ))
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
            eprintln!("SKIPPED {test}: no GPU adapter found (install mesa-vulkan-drivers for lavapipe; set RAILSWEEP_REQUIRE_GPU=1 to make this a failure)");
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
