//! The wgpu back end: WGSL compute shaders integrate one variant per invocation.
//!
//! Getting a device ([`acquire`]) is separate from running kernels ([`GpuBackend`]):
//! tests pass a device in. [`GpuBackend`] builds the bind-group layout and buffers once
//! and reuses them for every chunk; each vehicle shape present in a batch gets its own
//! kernel, generated from the Rust model ([`super::kernel`]) and compiled on first use,
//! then cached for the back end's life. Long runs are split into dispatches of
//! at most [`STEPS_PER_DISPATCH`] steps (no dispatch runs long enough to trip a driver
//! watchdog); states stay on the GPU between dispatches and progress is reported after
//! each. Batches larger than the device's buffer limits (read from the adapter) are
//! split into chunks. Only final states, modes, accumulators and status come back.

use super::kernel;
use super::layout::{GpuVehicle, Uniforms};
use super::{groups, initial_state, Backend, Progress, Run, VariantResult};
use crate::physics::accumulators::{Accum, N_ACCUM};
use crate::physics::vehicle::{Config, MAX_WS, N_STATE};
use crate::physics::Vehicle;
use anyhow::{anyhow, bail, Context, Result};
use std::borrow::Cow;
use std::collections::HashMap;
use wgpu::util::DeviceExt;

/// Which arithmetic the shader uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Arithmetic {
    /// Every operation fenced: bit-identical with the CPU back end on the drivers checked.
    Exact,
    /// No fences: the driver may fuse and reassociate.
    Fast,
}

/// Most steps per dispatch.
pub const STEPS_PER_DISPATCH: u32 = 250;
/// Most variant-steps per dispatch (about 3 s on lavapipe, milliseconds on a
/// datacentre GPU): no single dispatch runs long enough to trip a watchdog.
pub const DISPATCH_BUDGET: u64 = 4_000_000;
const WORKGROUP: u32 = 64;

/// A device and queue with what was learned about the adapter.
pub struct GpuContext {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// Adapter information (name, type, backend).
    pub info: wgpu::AdapterInfo,
    /// The limits the device was created with (the adapter's own).
    pub limits: wgpu::Limits,
}

/// Which adapters [`acquire`] accepts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AdapterChoice {
    /// Only a hardware GPU (discrete, integrated or virtual), not a CPU rasteriser.
    Hardware,
    /// Any adapter, a CPU implementation such as lavapipe included.
    Any,
}

/// Finds an adapter and opens a device with the adapter's own buffer limits.
/// `Ok(None)` when no suitable adapter exists.
pub fn acquire(choice: AdapterChoice) -> Result<Option<GpuContext>> {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    desc.backends = backends();
    let instance = wgpu::Instance::new(desc);
    let adapters = pollster::block_on(instance.enumerate_adapters(backends()));
    let rank = |a: &wgpu::Adapter| match a.get_info().device_type {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Other => 3,
        wgpu::DeviceType::Cpu => 4,
    };
    let mut adapters: Vec<_> = adapters
        .into_iter()
        .filter(|a| choice == AdapterChoice::Any || rank(a) <= 2)
        .collect();
    adapters.sort_by_key(rank);
    let Some(adapter) = adapters.into_iter().next() else {
        return Ok(None);
    };
    let info = adapter.get_info();
    let al = adapter.limits();
    let limits = wgpu::Limits {
        max_storage_buffer_binding_size: al.max_storage_buffer_binding_size,
        max_buffer_size: al.max_buffer_size,
        max_storage_buffers_per_shader_stage: al.max_storage_buffers_per_shader_stage.max(5),
        max_compute_workgroups_per_dimension: al.max_compute_workgroups_per_dimension,
        ..wgpu::Limits::default()
    };
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("railsweep"),
        required_features: wgpu::Features::empty(),
        required_limits: limits.clone(),
        ..Default::default()
    }))
    .with_context(|| format!("opening a device on {}", info.name))?;
    device.set_device_lost_callback(|reason, message| {
        eprintln!("railsweep: GPU device lost ({reason:?}): {message}");
    });
    Ok(Some(GpuContext {
        device,
        queue,
        info,
        limits,
    }))
}

fn backends() -> wgpu::Backends {
    wgpu::Backends::VULKAN | wgpu::Backends::METAL | wgpu::Backends::DX12
}

/// Buffers of one chunk capacity, reused across chunks.
struct Buffers {
    capacity: u32,
    uniforms: wgpu::Buffer,
    vehicles: wgpu::Buffer,
    state: wgpu::Buffer,
    modes: wgpu::Buffer,
    accum: wgpu::Buffer,
    status: wgpu::Buffer,
    readback: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
}

/// The GPU back end: layout and buffers built once, reused per batch; one pipeline per
/// vehicle shape, generated and compiled on first use.
pub struct GpuBackend {
    ctx: GpuContext,
    arith: Arithmetic,
    /// One kernel per vehicle and wheelset kind ([`kernel::Shape`]).
    pipelines: HashMap<kernel::Shape, wgpu::ComputePipeline>,
    pipeline_layout: wgpu::PipelineLayout,
    layout: wgpu::BindGroupLayout,
    buffers: Option<Buffers>,
    /// Chunk size in use.
    pub max_chunk: u32,
    /// Cap on workgroups along x (tests force the 2-D grid with it); `None`: the device limit.
    pub max_groups_x: Option<u32>,
    /// Largest chunk the device's limits allow.
    pub limit_chunk: u32,
}

fn storage_entry(binding: u32, read_only: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

impl GpuBackend {
    /// Builds the bind-group layout on `ctx` (kernels are generated per shape, on first use).
    pub fn new(ctx: GpuContext, arith: Arithmetic) -> Result<Self> {
        let device = &ctx.device;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("railsweep bindings"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
                storage_entry(1, true),
                storage_entry(2, false),
                storage_entry(3, false),
                storage_entry(4, false),
                storage_entry(5, false),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("railsweep pipeline layout"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        // Chunk size from the limits: the largest per-variant buffer decides.
        let per_variant = [
            std::mem::size_of::<GpuVehicle>() as u64,
            (N_STATE * 4) as u64,
            (N_ACCUM * 4) as u64,
        ];
        let binding = ctx.limits.max_storage_buffer_binding_size;
        let buffer = ctx.limits.max_buffer_size;
        let readback_per = ((N_STATE + MAX_WS + N_ACCUM + 2) * 4) as u64;
        let mut max_chunk = u64::MAX;
        for b in per_variant {
            max_chunk = max_chunk.min(binding.min(buffer) / b);
        }
        max_chunk = max_chunk.min(buffer / readback_per);
        let max_groups = ctx.limits.max_compute_workgroups_per_dimension as u64;
        max_chunk = max_chunk.min(max_groups * max_groups * WORKGROUP as u64);
        let max_chunk = max_chunk.min(1 << 22) as u32;
        if max_chunk == 0 {
            bail!(
                "device {} has buffer limits too small for one variant",
                ctx.info.name
            );
        }
        Ok(GpuBackend {
            ctx,
            arith,
            pipelines: HashMap::new(),
            pipeline_layout,
            layout,
            buffers: None,
            max_chunk,
            limit_chunk: max_chunk,
            max_groups_x: None,
        })
    }

    /// Caps the chunk size (to exercise chunking in tests, or to bound memory); `None`
    /// restores the largest chunk the device's limits allow.
    pub fn set_max_chunk(&mut self, n: Option<u32>) {
        self.max_chunk = match n {
            Some(n) => self.limit_chunk.min(n.max(1)),
            None => self.limit_chunk,
        };
    }

    /// Caps the workgroups along x (so a small batch dispatches as a 2-D grid).
    pub fn set_max_groups_x(&mut self, n: Option<u32>) {
        self.max_groups_x = n.map(|n| n.max(1));
    }

    /// The adapter's name and type.
    pub fn adapter(&self) -> &wgpu::AdapterInfo {
        &self.ctx.info
    }

    /// The kernel of `cfg`'s shape, generated and compiled the first time it is asked for.
    fn pipeline(&mut self, cfg: &Config) -> Result<()> {
        let shape = kernel::Shape::of(cfg);
        if self.pipelines.contains_key(&shape) {
            return Ok(());
        }
        let k = kernel::generate(shape, self.arith);
        let device = &self.ctx.device;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("railsweep kernel"),
            source: wgpu::ShaderSource::Wgsl(Cow::Owned(k.source)),
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("railsweep integrate"),
            layout: Some(&self.pipeline_layout),
            module: &module,
            entry_point: Some("integrate"),
            compilation_options: Default::default(),
            cache: None,
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            bail!(
                "the generated kernel for {shape} does not compile on {}: {e}",
                self.ctx.info.name
            );
        }
        self.pipelines.insert(shape, pipeline);
        Ok(())
    }

    fn buffers(&mut self, n: u32) -> &Buffers {
        let need = self.buffers.as_ref().is_none_or(|b| b.capacity < n);
        if need {
            let cap = n;
            let d = &self.ctx.device;
            let storage = |label: &str, bytes: u64, usage: wgpu::BufferUsages| {
                d.create_buffer(&wgpu::BufferDescriptor {
                    label: Some(label),
                    size: bytes.max(16),
                    usage,
                    mapped_at_creation: false,
                })
            };
            let rw = wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_DST
                | wgpu::BufferUsages::COPY_SRC;
            let c = cap as u64;
            let uniforms = storage(
                "uniforms",
                std::mem::size_of::<Uniforms>() as u64,
                wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            );
            let vehicles = storage("vehicles", c * std::mem::size_of::<GpuVehicle>() as u64, rw);
            let state = storage("state", c * (N_STATE * 4) as u64, rw);
            let modes = storage("modes", c * (MAX_WS * 4) as u64, rw);
            let accum = storage("accum", c * (N_ACCUM * 4) as u64, rw);
            let status = storage("status", c * 8, rw);
            let readback = storage(
                "readback",
                c * ((N_STATE + MAX_WS + N_ACCUM + 2) * 4) as u64,
                wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            );
            let bind_group = d.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("railsweep bind group"),
                layout: &self.layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: uniforms.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: vehicles.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: state.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 3,
                        resource: modes.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 4,
                        resource: accum.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 5,
                        resource: status.as_entire_binding(),
                    },
                ],
            });
            self.buffers = Some(Buffers {
                capacity: cap,
                uniforms,
                vehicles,
                state,
                modes,
                accum,
                status,
                readback,
                bind_group,
            });
        }
        self.buffers.as_ref().unwrap()
    }

    /// Integrates one chunk of variants that share `cfg`.
    fn run_chunk(
        &mut self,
        cfg: &Config,
        vehicles: &[&Vehicle<f32>],
        run: &Run,
        done_before: u64,
        total: u64,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<Vec<VariantResult>> {
        let n = vehicles.len() as u32;
        let n_us = n as usize;
        if n == 0 {
            return Ok(Vec::new());
        }
        // Host-side initial data, structure of arrays.
        let packed: Vec<GpuVehicle> = vehicles.iter().map(|v| GpuVehicle::pack(v)).collect();
        let s0: crate::physics::State<f32> = initial_state(*cfg, run.disturbance);
        let mut state = vec![0.0f32; N_STATE * n_us];
        for k in 0..N_STATE {
            state[k * n_us..(k + 1) * n_us].fill(s0.x[k]);
        }
        let modes = vec![0.0f32; MAX_WS * n_us];
        let a0 = Accum::<f32>::new().to_flat();
        let mut accum = vec![0.0f32; N_ACCUM * n_us];
        for k in 0..N_ACCUM {
            accum[k * n_us..(k + 1) * n_us].fill(a0[k]);
        }
        let status = vec![0u32; 2 * n_us];
        self.pipeline(cfg)?;
        self.buffers(n);
        let b = self.buffers.as_ref().unwrap();
        let q = &self.ctx.queue;
        q.write_buffer(&b.vehicles, 0, bytemuck::cast_slice(&packed));
        q.write_buffer(&b.state, 0, bytemuck::cast_slice(&state));
        q.write_buffer(&b.modes, 0, bytemuck::cast_slice(&modes));
        q.write_buffer(&b.accum, 0, bytemuck::cast_slice(&accum));
        q.write_buffer(&b.status, 0, bytemuck::cast_slice(&status));
        let groups_total = n.div_ceil(WORKGROUP);
        let max_dim = self
            .max_groups_x
            .unwrap_or(u32::MAX)
            .min(self.ctx.limits.max_compute_workgroups_per_dimension);
        let gx = groups_total.min(max_dim);
        let gy = groups_total.div_ceil(gx);
        let device = &self.ctx.device;
        let mut step0 = 0;
        // Bounded work per dispatch: at most STEPS_PER_DISPATCH steps and at most
        // DISPATCH_BUDGET variant-steps, so a large chunk gets shorter dispatches.
        let per_dispatch = (DISPATCH_BUDGET / n as u64).clamp(1, STEPS_PER_DISPATCH as u64) as u32;
        while step0 < run.steps {
            let nsteps = per_dispatch.min(run.steps - step0);
            let u = Uniforms::new(cfg, n, step0, nsteps, run);
            // A fresh small uniform buffer per dispatch keeps each dispatch's values.
            let ub = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("uniforms"),
                contents: bytemuck::bytes_of(&u),
                usage: wgpu::BufferUsages::COPY_SRC,
            });
            let mut enc =
                device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
            enc.copy_buffer_to_buffer(
                &ub,
                0,
                &b.uniforms,
                0,
                std::mem::size_of::<Uniforms>() as u64,
            );
            {
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("integrate"),
                    timestamp_writes: None,
                });
                pass.set_pipeline(&self.pipelines[&kernel::Shape::of(cfg)]);
                pass.set_bind_group(0, &b.bind_group, &[]);
                pass.dispatch_workgroups(gx, gy, 1);
            }
            let idx = q.submit([enc.finish()]);
            device
                .poll(wgpu::PollType::Wait {
                    submission_index: Some(idx),
                    timeout: Some(std::time::Duration::from_secs(600)),
                })
                .map_err(|e| anyhow!("GPU dispatch did not finish: {e}"))?;
            step0 += nsteps;
            progress(Progress {
                done: done_before + n as u64 * step0 as u64,
                total,
            });
            crate::interrupt::check()?;
        }
        // Read back state, modes, accumulators and status in one mapping.
        let sizes = [
            (N_STATE * 4) as u64 * n as u64,
            (MAX_WS * 4) as u64 * n as u64,
            (N_ACCUM * 4) as u64 * n as u64,
            8 * n as u64,
        ];
        let mut enc =
            device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
        let mut off = 0;
        for (buf, size) in [&b.state, &b.modes, &b.accum, &b.status].iter().zip(sizes) {
            enc.copy_buffer_to_buffer(buf, 0, &b.readback, off, size);
            off += size;
        }
        q.submit([enc.finish()]);
        let slice = b.readback.slice(0..off);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        device
            .poll(wgpu::PollType::Wait {
                submission_index: None,
                timeout: Some(std::time::Duration::from_secs(600)),
            })
            .map_err(|e| anyhow!("GPU readback did not finish: {e}"))?;
        rx.recv()?
            .map_err(|e| anyhow!("mapping the readback buffer: {e}"))?;
        let out = {
            let view = slice
                .get_mapped_range()
                .map_err(|e| anyhow!("reading the mapped readback buffer: {e}"))?;
            let words: &[u32] = bytemuck::cast_slice(&view);
            let f = |i: usize| f32::from_bits(words[i]);
            let (o_state, o_modes, o_acc) = (0, N_STATE * n_us, (N_STATE + MAX_WS) * n_us);
            let o_status = (N_STATE + MAX_WS + N_ACCUM) * n_us;
            (0..n_us)
                .map(|v| {
                    let mut r = VariantResult {
                        state: [0.0; N_STATE],
                        modes: [0.0; MAX_WS],
                        accum: [0.0; N_ACCUM],
                        diverged: words[o_status + 2 * v] != 0,
                        diverged_step: words[o_status + 2 * v + 1],
                    };
                    for k in 0..N_STATE {
                        r.state[k] = f(o_state + k * n_us + v);
                    }
                    for k in 0..MAX_WS {
                        r.modes[k] = f(o_modes + k * n_us + v);
                    }
                    for k in 0..N_ACCUM {
                        r.accum[k] = f(o_acc + k * n_us + v);
                    }
                    r
                })
                .collect()
        };
        b.readback.unmap();
        Ok(out)
    }
}

/// Variants per batch that keep a GPU of this type busy ([`Backend::preferred_batch`]):
/// a hardware GPU holds hundreds of thousands of resident threads (an H100: 132 SMs x
/// 2,048 = 270,336), so it gets 2^20 variants per batch, 3.9 waves of such a GPU,
/// capped by the chunk its buffer limits allow; a CPU Vulkan device (lavapipe) has a
/// few threads and keeps the CPU default.
pub fn preferred_batch_for(device_type: wgpu::DeviceType, limit_chunk: u32) -> usize {
    const HARDWARE_BATCH: usize = 1 << 20;
    match device_type {
        wgpu::DeviceType::DiscreteGpu
        | wgpu::DeviceType::IntegratedGpu
        | wgpu::DeviceType::VirtualGpu => HARDWARE_BATCH.min(limit_chunk as usize),
        wgpu::DeviceType::Cpu | wgpu::DeviceType::Other => crate::plan::DEFAULT_BATCH,
    }
    .max(1)
}

impl Backend for GpuBackend {
    fn preferred_batch(&self) -> usize {
        preferred_batch_for(self.ctx.info.device_type, self.limit_chunk)
    }

    fn name(&self) -> String {
        format!(
            "gpu ({}, {:?}, {:?}, {} arithmetic)",
            self.ctx.info.name,
            self.ctx.info.device_type,
            self.ctx.info.backend,
            match self.arith {
                Arithmetic::Exact => "exact",
                Arithmetic::Fast => "fast",
            }
        )
    }

    fn run(
        &mut self,
        vehicles: &[Vehicle<f32>],
        run: &Run,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<Vec<VariantResult>> {
        let total = vehicles.len() as u64 * run.steps as u64;
        let mut out: Vec<Option<VariantResult>> = vec![None; vehicles.len()];
        let mut done = 0u64;
        for (cfg, idx) in groups(vehicles) {
            for chunk in idx.chunks(self.max_chunk as usize) {
                let vs: Vec<&Vehicle<f32>> = chunk.iter().map(|&i| &vehicles[i]).collect();
                let res = self.run_chunk(&cfg, &vs, run, done, total, progress)?;
                done += chunk.len() as u64 * run.steps as u64;
                for (&i, r) in chunk.iter().zip(res) {
                    out[i] = Some(r);
                }
            }
        }
        Ok(out
            .into_iter()
            .map(|r| r.expect("every variant integrated"))
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hardware_gpu_gets_a_batch_that_fills_it_and_lavapipe_the_cpu_default() {
        use wgpu::DeviceType as D;
        // 2^20 variants: 3.9 waves of an H100's 270,336 resident threads.
        assert_eq!(preferred_batch_for(D::DiscreteGpu, 1 << 22), 1 << 20);
        assert_eq!(preferred_batch_for(D::IntegratedGpu, 1 << 22), 1 << 20);
        // Never more than the device's buffer limits allow in one chunk.
        assert_eq!(preferred_batch_for(D::DiscreteGpu, 100_000), 100_000);
        assert_eq!(
            preferred_batch_for(D::Cpu, 1 << 22),
            crate::plan::DEFAULT_BATCH
        );
        assert_eq!(
            preferred_batch_for(D::Other, 1 << 22),
            crate::plan::DEFAULT_BATCH
        );
    }
}
