//! The maps drawn by the GPU against the CPU's, pixel for pixel: the set of synthetic
//! maps both `railsweep check` and the test suite draw through both [`Painter`]s, and
//! the report of where they differ.
//!
//! The GPU kernel (`shaders/map_cells.wgsl`) does integer arithmetic only on cell codes
//! the host computed in `f64` ([`super::HeatPanel::shown_cells`]) and on the contour
//! lines' pieces in 1/256 px ([`super::lines`]), so on any conforming
//! device the two images are expected to be identical; the allowance for a
//! hardware GPU is one level per channel, and [`MapComparison::passed`] applies it.

use super::contour::Side;
use super::gpu::MapRenderer;
use super::heatmap::{HeatPanel, Painter, FLAG_DIVERGED, FLAG_HATCH_BACK};
use super::{Colormap, ContourLevel, HeatAxis, Heatmap};
use crate::engine::gpu::GpuContext;
use anyhow::Result;
use std::fmt;

/// The most a channel of a GPU-drawn pixel may differ from the CPU's [levels of 255].
pub const MAX_CHANNEL_DIFFERENCE: u8 = 1;

/// One map of the comparison set: cells per panel, panel size, and whether it is drawn
/// in 64-pixel tiles (the path taken past the texture limit).
#[derive(Clone, Copy, Debug)]
struct Case {
    nx: usize,
    ny: usize,
    panel_w: u32,
    panel_h: u32,
    tiled: bool,
}

/// The maps compared: cell counts that do not divide the panel, panel widths that are
/// no multiple of 64 pixels (the 256-byte row padding of the read-back), a single row,
/// a square, one map tiled.
const CASES: [Case; 4] = [
    Case {
        nx: 7,
        ny: 5,
        panel_w: 333,
        panel_h: 217,
        tiled: false,
    },
    Case {
        nx: 40,
        ny: 33,
        panel_w: 501,
        panel_h: 377,
        tiled: true,
    },
    Case {
        nx: 3,
        ny: 1,
        panel_w: 90,
        panel_h: 70,
        tiled: false,
    },
    Case {
        nx: 64,
        ny: 64,
        panel_w: 260,
        panel_h: 260,
        tiled: false,
    },
];

/// xorshift64* on `state` (never 0): uniform in [0, 1).
fn uniform(state: &mut u64) -> f64 {
    *state ^= *state >> 12;
    *state ^= *state << 25;
    *state ^= *state >> 27;
    (state.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
}

/// The `k`-th map of the set for `seed`: three panels on one scale (random values of
/// very different magnitudes, 5 % empty, 2.5 % hatched each way and 3 % each of cells beyond the
/// colour bar's top and bottom (`±inf`), a constant panel), the
/// `k`-th colormap in turn, two contour levels, and a boundary line in panel b (the
/// edge of a random 0/1 field, as a map's stability boundary).
fn map_of(case: Case, k: usize, state: &mut u64) -> Heatmap {
    let Case { nx, ny, .. } = case;
    let mut field = |scale: f64| -> (Vec<f64>, Vec<u8>) {
        let mut v = Vec::with_capacity(nx * ny);
        let mut f = Vec::with_capacity(nx * ny);
        for _ in 0..nx * ny {
            let u = uniform(state);
            v.push(if u < 0.05 {
                f64::NAN
            } else if (0.1..0.13).contains(&u) {
                f64::INFINITY
            } else if (0.13..0.16).contains(&u) {
                f64::NEG_INFINITY
            } else {
                (uniform(state) - 0.3) * scale
            });
            f.push(if (0.05..0.075).contains(&u) {
                FLAG_DIVERGED
            } else if (0.075..0.1).contains(&u) {
                FLAG_HATCH_BACK
            } else {
                0
            });
        }
        (v, f)
    };
    let (v1, f1) = field(100.0);
    let (v2, f2) = field(1e-3);
    let edge: Vec<f64> = (0..nx * ny)
        .map(|_| {
            let u = uniform(state);
            if u < 0.05 {
                f64::NAN
            } else {
                (u < 0.5) as u8 as f64
            }
        })
        .collect();
    let mut heat = Heatmap::new(
        HeatAxis::new("x", (0..nx).map(|i| i as f64).collect()),
        HeatAxis::new("y", (0..ny).map(|i| i as f64).collect()),
        Vec::new(),
    );
    heat.panels = vec![
        HeatPanel {
            title: "a".into(),
            values: v1,
            flags: f1,
            boundary: Vec::new(),
        },
        HeatPanel {
            title: "b".into(),
            values: v2,
            flags: f2,
            boundary: edge,
        },
        HeatPanel {
            title: "c".into(),
            values: vec![4.0; nx * ny],
            flags: Vec::new(),
            boundary: Vec::new(),
        },
    ];
    heat.colormap = Colormap::ALL[k % Colormap::ALL.len()];
    // A labelled level through panel a, an unlabelled one through a and b, ticked
    // each way (the boundary too).
    heat.contours = vec![
        ContourLevel {
            value: 10.0,
            label: "10".into(),
            ticks: Some(Side::Below),
        },
        ContourLevel {
            value: 1e-4,
            label: String::new(),
            ticks: Some(Side::Above),
        },
    ];
    heat.boundary = Some(super::heatmap::BoundaryLine {
        level: 0.5,
        legend: "stability boundary".into(),
        ticks: Some(Side::Above),
    });
    heat.above_label = "above".into();
    heat.below_label = "below".into();
    heat.width = 3 * case.panel_w + 200;
    heat.height = case.panel_h + 150;
    heat
}

/// The first pixel that differs, and where.
#[derive(Clone, Debug, PartialEq)]
pub struct FirstDifference {
    /// Which map of the set (from 0).
    pub map: usize,
    /// Its cells per panel (x by y).
    pub cells: (usize, usize),
    /// Its colormap.
    pub colormap: &'static str,
    /// The pixel (from the top left).
    pub pixel: (u32, u32),
    /// The CPU's RGBA.
    pub cpu: [u8; 4],
    /// The GPU's RGBA.
    pub gpu: [u8; 4],
}

/// What [`compare_painters`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct MapComparison {
    /// The seed the fields were drawn from.
    pub seed: u64,
    /// The adapter the GPU kernel ran on.
    pub adapter: String,
    /// Maps drawn through both painters.
    pub maps: usize,
    /// Pixels compared (all maps).
    pub pixels: u64,
    /// Pixels whose RGBA differs in any channel.
    pub differing: u64,
    /// The largest difference of one channel [levels].
    pub worst_channel: u8,
    /// The first differing pixel, if any.
    pub first: Option<FirstDifference>,
}

impl MapComparison {
    /// Within the allowance: no channel of any pixel more than
    /// [`MAX_CHANNEL_DIFFERENCE`] levels from the CPU's.
    pub fn passed(&self) -> bool {
        self.worst_channel <= MAX_CHANNEL_DIFFERENCE
    }

    /// Identical images.
    pub fn identical(&self) -> bool {
        self.differing == 0
    }
}

impl fmt::Display for MapComparison {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "maps (seed {}, {}): {} maps, {} pixels drawn on the CPU and on the GPU: ",
            self.seed, self.adapter, self.maps, self.pixels
        )?;
        match &self.first {
            None => write!(f, "identical"),
            Some(d) => write!(
                f,
                "{} pixels differ ({:.4} %), worst channel {} level(s) (allowed {MAX_CHANNEL_DIFFERENCE}); first: map {} ({} x {} cells, {}) at ({}, {}): cpu {:?}, gpu {:?} — {}",
                self.differing,
                100.0 * self.differing as f64 / self.pixels.max(1) as f64,
                self.worst_channel,
                d.map,
                d.cells.0,
                d.cells.1,
                d.colormap,
                d.pixel.0,
                d.pixel.1,
                d.cpu,
                d.gpu,
                if self.passed() { "within the allowance" } else { "FAILED" }
            ),
        }
    }
}

/// Draws the comparison set for `seed` through the CPU painter and through `renderer`
/// on `ctx`, and compares every pixel. `renderer.tile_side` and
/// `renderer.segments_per_dispatch` are set and restored for the tiled map (tiles of
/// 64 px, the contour in dispatches of 50 segments).
pub fn compare_painters(
    ctx: &GpuContext,
    renderer: &mut MapRenderer,
    seed: u64,
) -> Result<MapComparison> {
    let mut state = seed | 1;
    let saved = (renderer.tile_side, renderer.segments_per_dispatch);
    let mut out = MapComparison {
        seed,
        adapter: ctx.info.name.clone(),
        maps: 0,
        pixels: 0,
        differing: 0,
        worst_channel: 0,
        first: None,
    };
    for (k, case) in CASES.into_iter().enumerate() {
        let heat = map_of(case, k, &mut state);
        (renderer.tile_side, renderer.segments_per_dispatch) = if case.tiled {
            (Some(64), Some(50))
        } else {
            saved
        };
        let cpu = heat.render_on(&Painter::Cpu);
        let gpu = heat.render_on(&Painter::Gpu {
            renderer: &*renderer,
            ctx,
        });
        (renderer.tile_side, renderer.segments_per_dispatch) = saved;
        let (cpu, gpu) = (cpu?, gpu?);
        anyhow::ensure!(
            (cpu.width, cpu.height) == (gpu.width, gpu.height),
            "map {k}: the CPU drew {} x {} pixels, the GPU {} x {}",
            cpu.width,
            cpu.height,
            gpu.width,
            gpu.height
        );
        for (i, (a, b)) in cpu
            .rgba
            .chunks_exact(4)
            .zip(gpu.rgba.chunks_exact(4))
            .enumerate()
        {
            if a == b {
                continue;
            }
            out.differing += 1;
            let worst = a.iter().zip(b).map(|(x, y)| x.abs_diff(*y)).max();
            out.worst_channel = out.worst_channel.max(worst.unwrap_or(0));
            if out.first.is_none() {
                out.first = Some(FirstDifference {
                    map: k,
                    cells: (case.nx, case.ny),
                    colormap: heat.colormap.name(),
                    pixel: (i as u32 % cpu.width, i as u32 / cpu.width),
                    cpu: a.try_into().expect("4 bytes"),
                    gpu: b.try_into().expect("4 bytes"),
                });
            }
        }
        out.maps += 1;
        out.pixels += (cpu.rgba.len() / 4) as u64;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn report(differing: u64, worst: u8) -> MapComparison {
        MapComparison {
            seed: 7,
            adapter: "test".into(),
            maps: 4,
            pixels: 1000,
            differing,
            worst_channel: worst,
            first: (differing > 0).then(|| FirstDifference {
                map: 1,
                cells: (40, 33),
                colormap: "viridis",
                pixel: (3, 4),
                cpu: [1, 2, 3, 255],
                gpu: [1, 2, 3 + worst, 255],
            }),
        }
    }

    #[test]
    fn the_allowance_is_one_level_per_channel() {
        assert!(report(0, 0).passed() && report(0, 0).identical());
        assert!(report(5, 1).passed() && !report(5, 1).identical());
        assert!(!report(5, 2).passed());
        let text = report(5, 2).to_string();
        assert!(text.contains("5 pixels differ (0.5000 %)"), "{text}");
        assert!(text.contains("worst channel 2 level(s)") && text.contains("FAILED"));
        assert!(report(0, 0).to_string().ends_with("identical"));
    }

    #[test]
    fn the_set_depends_on_the_seed_and_holds_empty_and_hatched_cells() {
        let (mut a, mut b) = (1u64, 2u64);
        let ma = map_of(CASES[1], 1, &mut a);
        let mb = map_of(CASES[1], 1, &mut b);
        assert_ne!(
            ma.panels[0].values[0].to_bits(),
            mb.panels[0].values[0].to_bits()
        );
        let p = &ma.panels[0];
        assert!(p.values.iter().any(|v| v.is_nan()));
        assert!(p.flags.contains(&FLAG_DIVERGED));
        assert!(p.flags.contains(&FLAG_HATCH_BACK));
        assert_eq!(p.values.len(), 40 * 33);
    }
}
