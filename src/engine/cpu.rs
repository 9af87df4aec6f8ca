//! The rayon CPU back end: every variant through [`super::integrate_variant`], the
//! same `f32` operations in the same order as the WGSL shader, in parallel over
//! variants. It is what users without a GPU run.

use super::lanes::{integrate_lanes, lane_width};
use super::{groups, integrate_variant, Backend, Progress, Run, Started, VariantResult};
use crate::physics::Vehicle;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};

/// CPU back end over rayon's global thread pool.
#[derive(Clone, Debug, Default)]
pub struct CpuBackend {
    /// Integrate one variant at a time instead of in lanes (the reference path).
    pub scalar: bool,
}

impl Backend for CpuBackend {
    fn name(&self) -> String {
        format!(
            "cpu (rayon, {} threads, f32, {})",
            rayon::current_num_threads(),
            if self.scalar {
                "scalar".to_string()
            } else {
                format!("lanes of {}, {}", lane_width(), super::lanes::lane_isa())
            }
        )
    }

    fn start(
        &mut self,
        vehicles: &[Vehicle<f32>],
        run: &Run,
        progress: &mut dyn FnMut(Progress),
    ) -> anyhow::Result<Started> {
        self.integrate(vehicles, run, progress).map(Started::Done)
    }
}

impl CpuBackend {
    /// Integrates every variant: lane groups of one configuration each, in parallel over
    /// rayon's pool, progress and the interrupt check after every 4,096 variants.
    fn integrate(
        &self,
        vehicles: &[Vehicle<f32>],
        run: &Run,
        progress: &mut dyn FnMut(Progress),
    ) -> anyhow::Result<Vec<VariantResult>> {
        let total = vehicles.len() as u64 * run.steps as u64;
        let done = AtomicU64::new(0);
        let mut out = Vec::with_capacity(vehicles.len());
        // Chunks so progress can be reported between them.
        // Lane groups of one configuration each, in parallel; results back in input order.
        let mut slots: Vec<Option<VariantResult>> = vec![None; vehicles.len()];
        for (_, idx) in groups(vehicles) {
            for chunk in idx.chunks(4096) {
                let part: Vec<(usize, VariantResult)> = chunk
                    .par_chunks(lane_width())
                    .flat_map_iter(|lanes| {
                        let vs: Vec<&Vehicle<f32>> = lanes.iter().map(|&i| &vehicles[i]).collect();
                        let r = if self.scalar {
                            vs.iter().map(|v| integrate_variant(v, run)).collect()
                        } else {
                            integrate_lanes(&vs, run)
                        };
                        done.fetch_add(run.steps as u64 * lanes.len() as u64, Ordering::Relaxed);
                        lanes.iter().copied().zip(r).collect::<Vec<_>>()
                    })
                    .collect();
                for (i, r) in part {
                    slots[i] = Some(r);
                }
                progress(Progress {
                    done: done.load(Ordering::Relaxed),
                    total,
                });
                crate::interrupt::check()?;
            }
        }
        out.extend(
            slots
                .into_iter()
                .map(|r| r.expect("every variant integrated")),
        );
        Ok(out)
    }
}
