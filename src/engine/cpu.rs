//! The rayon CPU back end: every variant through [`super::integrate_variant`], the
//! same `f32` operations in the same order as the WGSL shader, in parallel over
//! variants. It is what users without a GPU run.

use super::{integrate_variant, Backend, Progress, Run, VariantResult};
use crate::physics::Vehicle;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};

/// CPU back end over rayon's global thread pool.
#[derive(Clone, Debug, Default)]
pub struct CpuBackend;

impl Backend for CpuBackend {
    fn name(&self) -> String {
        format!("cpu (rayon, {} threads, f32)", rayon::current_num_threads())
    }

    fn run(
        &mut self,
        vehicles: &[Vehicle<f32>],
        run: &Run,
        progress: &mut dyn FnMut(Progress),
    ) -> anyhow::Result<Vec<VariantResult>> {
        let total = vehicles.len() as u64 * run.steps as u64;
        let done = AtomicU64::new(0);
        let mut out = Vec::with_capacity(vehicles.len());
        // Chunks so progress can be reported between them.
        for chunk in vehicles.chunks(4096) {
            let part: Vec<VariantResult> = chunk
                .par_iter()
                .map(|v| {
                    let r = integrate_variant(v, run);
                    done.fetch_add(run.steps as u64, Ordering::Relaxed);
                    r
                })
                .collect();
            out.extend(part);
            progress(Progress {
                done: done.load(Ordering::Relaxed),
                total,
            });
        }
        Ok(out)
    }
}
