//! The data layer of a map on the GPU: `shaders/map_cells.wgsl`, two compute pipelines
//! that write each pixel of a panel's plot box (its nearest cell through the colormap,
//! grey without a value, striped where hatched, the contour lines over it) into an
//! offscreen `rgba8uint` storage texture (no window, no surface), copied into a buffer
//! with rows padded to wgpu's 256-byte `bytes_per_row` alignment and read back without
//! the padding. The frame (axes, ticks, text, colour bar, contour labels) is composited
//! on the CPU as for the CPU path, so a map drawn on either is the same picture: both
//! draw from the same integers (the codes of the cells the pixels show,
//! [`HeatPanel::shown_cells`], computed once on the host in `f64`, and the lines' pieces in 1/256 px, [`super::lines`]) with
//! integer arithmetic only, and the test `maps::gpu_and_cpu_draw_the_same_pixels`
//! requires identical pixels.
//!
//! As wgpu's `hello_compute` / `repeated_compute`: the device comes from outside
//! ([`crate::engine::gpu::acquire`]); the pipeline, its layout and the colormap
//! buffers are built once in [`MapRenderer`] and reused for every panel.

use anyhow::{ensure, Context, Result};
use wgpu::util::DeviceExt;

use super::heatmap::{beyond_colors, hatch_colors, no_value_color, HeatPanel, Scale};
use super::lines::{Lines, Segment};
use super::Colormap;
use crate::engine::gpu::GpuContext;

/// The kernel's source.
pub const SOURCE: &str = include_str!("../../shaders/map_cells.wgsl");

/// The workgroup's side (8 x 8 pixels), as in the kernel.
const GROUP: u32 = 8;

/// Invocations per workgroup of the `lines` entry point, as in the kernel.
const LINE_GROUP: u32 = 64;

/// Packs an RGBA colour as the kernel reads it (r in the low byte).
fn pack(c: [u8; 4]) -> u32 {
    u32::from_le_bytes(c)
}

/// A map's data layer that the GPU failed to draw (a device error, a limit, a lost
/// readback): the error [`crate::map::write_all_on`] falls back to the CPU on, unlike
/// errors of the result files, which the CPU would meet again.
#[derive(Debug, thiserror::Error)]
#[error("the GPU could not draw the data layer: {0}")]
pub struct GpuDrawError(pub String);

/// The GPU renderer of map data layers: the two compute pipelines (the cells, the
/// contour lines), their bind group layout, and each colormap's table on the device.
pub struct MapRenderer {
    pipeline: wgpu::ComputePipeline,
    lines: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    /// One table per [`Colormap::ALL`], in that order: its 256 entries, then no value,
    /// hatch dark, hatch light, over, under.
    tables: Vec<wgpu::Buffer>,
    /// The largest tile side [px]: the device's texture limit, and a tile's coverage
    /// buffer (4 bytes a pixel) within its storage binding limit.
    max_side: u32,
    /// The most segments one dispatch of `lines` binds (the storage binding limit).
    max_segments: usize,
    /// The most workgroups of a dispatch's dimension.
    max_groups: u32,
    /// A smaller tile side [px] (tests of the tiling); `None`: the device's limit.
    pub tile_side: Option<u32>,
    /// Fewer segments per dispatch of `lines` [segments] (tests of the chunking);
    /// `None`: as many as one storage binding holds.
    pub segments_per_dispatch: Option<usize>,
}

/// Defines [`Params`] and [`PARAMS_FIELDS`] from one list; the test
/// `shaders::the_map_kernel_validates` requires the WGSL struct's members (names and
/// offsets by naga's layouter) and size to be these.
macro_rules! params_layout {
    ($( $( #[doc = $doc:literal] )* $name:ident : $ty:ty ),* $(,)?) => {
        /// The kernel's uniforms, as `Params` in the WGSL.
        #[repr(C)]
        #[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
        pub struct Params {
            $( $( #[doc = $doc] )* pub $name: $ty, )*
        }

        /// Every field of [`Params`]: (name, byte offset).
        pub const PARAMS_FIELDS: &[(&str, usize)] = &[
            $( (stringify!($name), std::mem::offset_of!(Params, $name)), )*
        ];
    };
}

params_layout! {
    /// Columns of the shown cells' codes ([`super::heatmap::ShownCells::nc`]).
    nc: u32,
    /// The box's width [px].
    w: u32,
    /// The box's height [px].
    h: u32,
    /// Canvas position of the box's top-left pixel (the hatching is in canvas
    /// coordinates).
    ox: i32,
    /// Canvas position of the box's top-left pixel.
    oy: i32,
    /// This dispatch's tile: its first pixel in the box.
    tx: u32,
    /// This dispatch's tile: its first pixel in the box.
    ty: u32,
    /// The tile's width [px].
    tw: u32,
    /// The tile's height [px].
    th: u32,
    /// The segments of this dispatch of `lines`.
    n_segments: u32,
    /// Invocations per row of the `lines` dispatch (two-dimensional past the
    /// workgroup count limit).
    stride: u32,
    /// The stroke's reach [1/256 px] ([`super::lines::reach`]).
    reach: i32,
    /// The line colour, RGBA packed as the tables.
    line: u32,
    /// The halo's width beyond the reach [1/256 px] ([`super::lines::Lines::halo`]).
    halo: i32,
    /// The halo's colour, RGBA packed as the tables.
    halo_color: u32,
    /// Unused: a uniform struct is whole 16-byte rows.
    pad: u32,
}

impl MapRenderer {
    /// Builds the pipeline on `ctx`'s device.
    pub fn new(ctx: &GpuContext) -> MapRenderer {
        let device = &ctx.device;
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("map_cells"),
            source: wgpu::ShaderSource::Wgsl(SOURCE.into()),
        });
        let storage = |binding, read_only| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("map_cells"),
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
                storage(1, true),
                storage(2, true),
                wgpu::BindGroupLayoutEntry {
                    binding: 3,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::StorageTexture {
                        access: wgpu::StorageTextureAccess::WriteOnly,
                        format: wgpu::TextureFormat::Rgba8Uint,
                        view_dimension: wgpu::TextureViewDimension::D2,
                    },
                    count: None,
                },
                storage(4, true),
                storage(5, false),
                storage(6, true),
                storage(7, true),
            ],
        });
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("map_cells"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let entry = |name| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(name),
                layout: Some(&pl),
                module: &module,
                entry_point: Some(name),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        let (pipeline, lines) = (entry("main"), entry("lines"));
        let tables = Colormap::ALL
            .iter()
            .map(|cm| {
                let mut t: Vec<u32> = cm
                    .table()
                    .iter()
                    .map(|&[r, g, b]| pack([r, g, b, 255]))
                    .collect();
                let (dark, light) = hatch_colors(*cm);
                let (over, under) = beyond_colors(*cm);
                t.extend([no_value_color(*cm), dark, light, over, under].map(pack));
                device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some(cm.name()),
                    contents: bytemuck::cast_slice(&t),
                    usage: wgpu::BufferUsages::STORAGE,
                })
            })
            .collect();
        let binding = ctx
            .limits
            .max_storage_buffer_binding_size
            .min(ctx.limits.max_buffer_size)
            .max(4 * 64 * 64);
        let cov_side = ((binding / 4) as f64).sqrt() as u32 / GROUP * GROUP;
        MapRenderer {
            pipeline,
            lines,
            layout,
            tables,
            max_side: ctx.limits.max_texture_dimension_2d.min(cov_side),
            max_segments: (binding / std::mem::size_of::<Segment>() as u64) as usize,
            max_groups: ctx.limits.max_compute_workgroups_per_dimension.max(1),
            tile_side: None,
            segments_per_dispatch: None,
        }
    }

    /// [`HeatPanel::data_layer`] on the GPU: the same arguments, the same pixels. A box
    /// wider or taller than the device's texture limit is drawn in tiles; more
    /// segments than one binding holds, in several dispatches of `lines`.
    #[allow(clippy::too_many_arguments)]
    pub fn data_layer(
        &self,
        ctx: &GpuContext,
        panel: &HeatPanel,
        dims: (usize, usize),
        scale: Scale,
        colormap: Colormap,
        size: (u32, u32),
        origin: (i64, i64),
        lines: &Lines,
    ) -> Result<Vec<u8>> {
        let (nx, ny) = dims;
        let (w, h) = size;
        let mut out = vec![0u8; w as usize * h as usize * 4];
        let shown = panel.shown_cells(dims, scale, size);
        if shown.codes.is_empty() {
            return Ok(out);
        }
        // The kernel's index into the codes is 32-bit (at most the box's pixels).
        ensure!(
            shown.codes.len() < 1 << 32,
            "a {w} x {h} px box is beyond the GPU renderer's 32-bit cell index"
        );
        let device = &ctx.device;
        // Errors of the device (a buffer beyond its limits, out of memory) come back
        // as errors, not as wgpu's default panic.
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let storage = |label, data: &[u32]| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytemuck::cast_slice(data),
                usage: wgpu::BufferUsages::STORAGE,
            })
        };
        let codes = storage("map cell codes", &shown.codes);
        let cols = storage("map pixel columns", &shown.cols);
        let rows = storage("map pixel rows", &shown.rows);
        // The segments in chunks of at most one binding (one placeholder when there are
        // none: a binding cannot be empty; `lines` is not dispatched for it).
        let placeholder = [Segment::default()];
        let chunk = self.segments_per_dispatch.unwrap_or(self.max_segments);
        let chunks: Vec<(&[Segment], u32)> = if lines.segments.is_empty() {
            vec![(&placeholder[..], 0)]
        } else {
            let chunks = lines
                .segments
                .chunks(chunk.clamp(1, self.max_segments.max(1)));
            chunks.map(|c| (c, c.len() as u32)).collect()
        };
        let seg_buffers: Vec<(wgpu::Buffer, u32)> = chunks
            .into_iter()
            .map(|(c, n)| {
                let b = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("map contour segments"),
                    contents: bytemuck::cast_slice(c),
                    usage: wgpu::BufferUsages::STORAGE,
                });
                (b, n)
            })
            .collect();
        if let Some(e) = pollster::block_on(scope.pop()) {
            anyhow::bail!(
                "uploading {} of {nx} x {ny} cells and {} contour segments to the GPU: {e}",
                shown.codes.len(),
                lines.segments.len()
            );
        }
        let cm = Colormap::ALL
            .iter()
            .position(|c| *c == colormap)
            .context("a colormap without a table")?;
        // Tiles of at most the texture limit (`max_side`, or `tile_side` when set):
        // each dispatch draws pixels `tx .. tx + tw` of the box with the box's cell
        // mapping (`cols`, `rows`).
        let side = self.tile_side.unwrap_or(self.max_side).max(GROUP);
        let mut ty = 0;
        while ty < h {
            let th = side.min(h - ty);
            let mut tx = 0;
            while tx < w {
                let tw = side.min(w - tx);
                let tile = self.tile(
                    ctx,
                    [&codes, &cols, &rows],
                    &seg_buffers,
                    cm,
                    shown.nc as u32,
                    (w, h),
                    (tx, ty),
                    (tw, th),
                    origin,
                    lines,
                )?;
                for row in 0..th as usize {
                    let src = &tile[row * tw as usize * 4..(row + 1) * tw as usize * 4];
                    let d0 = ((ty as usize + row) * w as usize + tx as usize) * 4;
                    out[d0..d0 + src.len()].copy_from_slice(src);
                }
                tx += tw;
            }
            ty += th;
        }
        Ok(out)
    }

    /// One tile: pixels `offset .. offset + tile` of a `size` box: the coverage buffer
    /// zeroed, `lines` once per segment buffer, then the cells (the shown cells' codes
    /// with their pixel columns and rows, `nc` codes a row).
    #[allow(clippy::too_many_arguments)]
    fn tile(
        &self,
        ctx: &GpuContext,
        [codes, cols, rows]: [&wgpu::Buffer; 3],
        seg_buffers: &[(wgpu::Buffer, u32)],
        cm: usize,
        nc: u32,
        (w, h): (u32, u32),
        (tx, ty): (u32, u32),
        (tw, th): (u32, u32),
        origin: (i64, i64),
        lines: &Lines,
    ) -> Result<Vec<u8>> {
        let device = &ctx.device;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let tile_params = Params {
            nc,
            w,
            h,
            ox: origin.0 as i32,
            oy: origin.1 as i32,
            tx,
            ty,
            tw,
            th,
            n_segments: 0,
            stride: 0,
            reach: lines.reach,
            line: pack(lines.color),
            halo: lines.halo,
            halo_color: pack(lines.halo_color),
            pad: 0,
        };
        let cov = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("map line coverage"),
            size: tw as u64 * th as u64 * 4,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("map tile"),
            size: wgpu::Extent3d {
                width: tw,
                height: th,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba8Uint,
            usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&Default::default());
        // One bind group per segment buffer, each with its own count; the cells pass
        // takes the last.
        let binds: Vec<(wgpu::BindGroup, u32, (u32, u32))> = seg_buffers
            .iter()
            .map(|(segs, n)| {
                let groups = n.div_ceil(LINE_GROUP);
                let gx = groups.clamp(1, self.max_groups);
                let gy = groups.div_ceil(gx);
                let params = Params {
                    n_segments: *n,
                    stride: gx * LINE_GROUP,
                    ..tile_params
                };
                let uniforms = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("map params"),
                    contents: bytemuck::bytes_of(&params),
                    usage: wgpu::BufferUsages::UNIFORM,
                });
                let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("map_cells"),
                    layout: &self.layout,
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: uniforms.as_entire_binding(),
                        },
                        wgpu::BindGroupEntry {
                            binding: 1,
                            resource: codes.as_entire_binding(),
                        },
                        wgpu::BindGroupEntry {
                            binding: 2,
                            resource: self.tables[cm].as_entire_binding(),
                        },
                        wgpu::BindGroupEntry {
                            binding: 3,
                            resource: wgpu::BindingResource::TextureView(&view),
                        },
                        wgpu::BindGroupEntry {
                            binding: 4,
                            resource: segs.as_entire_binding(),
                        },
                        wgpu::BindGroupEntry {
                            binding: 5,
                            resource: cov.as_entire_binding(),
                        },
                        wgpu::BindGroupEntry {
                            binding: 6,
                            resource: cols.as_entire_binding(),
                        },
                        wgpu::BindGroupEntry {
                            binding: 7,
                            resource: rows.as_entire_binding(),
                        },
                    ],
                });
                (bind, *n, (gx, gy))
            })
            .collect();
        // Rows padded to the copy alignment (256 bytes).
        let row = tw * 4;
        let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let padded = row.div_ceil(align) * align;
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("map readback"),
            size: padded as u64 * th as u64,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut enc = device.create_command_encoder(&Default::default());
        enc.clear_buffer(&cov, 0, None);
        for (bind, n, (gx, gy)) in &binds {
            if *n > 0 {
                let mut pass = enc.begin_compute_pass(&Default::default());
                pass.set_pipeline(&self.lines);
                pass.set_bind_group(0, bind, &[]);
                pass.dispatch_workgroups(*gx, *gy, 1);
            }
        }
        if let Some((bind, _, _)) = binds.last() {
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, bind, &[]);
            pass.dispatch_workgroups(tw.div_ceil(GROUP), th.div_ceil(GROUP), 1);
        }
        enc.copy_texture_to_buffer(
            texture.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded),
                    rows_per_image: Some(th),
                },
            },
            wgpu::Extent3d {
                width: tw,
                height: th,
                depth_or_array_layers: 1,
            },
        );
        ctx.queue.submit([enc.finish()]);
        if let Some(e) = pollster::block_on(scope.pop()) {
            anyhow::bail!("drawing a {tw} x {th} px tile of a map on the GPU: {e}");
        }
        let slice = readback.slice(..);
        let (tx_s, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx_s.send(r);
        });
        device
            .poll(wgpu::PollType::wait_indefinitely())
            .context("waiting for the map kernel")?;
        rx.recv()
            .context("the map readback was dropped")?
            .context("mapping the map readback")?;
        let data = slice
            .get_mapped_range()
            .map_err(|e| anyhow::anyhow!("reading the map readback: {e}"))?;
        let mut out = Vec::with_capacity((row * th) as usize);
        for r in 0..th as usize {
            out.extend_from_slice(&data[r * padded as usize..r * padded as usize + row as usize]);
        }
        drop(data);
        readback.unmap();
        Ok(out)
    }
}
