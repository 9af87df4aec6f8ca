//! The maps of a result: `railsweep render` (its maps again, a new one, bad input), and
//! the GPU data layer against the CPU's, pixel for pixel.

use crate::cli::{assert_maps, ok_in, Dir, TINY_SWEEP};
use railsweep::engine::gpu::{acquire, AdapterChoice};
use railsweep::render::compare::compare_painters;
use railsweep::render::gpu::MapRenderer;
use railsweep::render::heatmap::{HeatPanel, Painter, FLAG_DIVERGED, FLAG_HATCH_BACK};
use railsweep::render::{ContourLevel, HeatAxis, Heatmap};

fn tiny_result() -> Dir {
    let dir = Dir::new();
    dir.write("sweep.toml", TINY_SWEEP);
    ok_in(
        &dir,
        &["run", "sweep.toml", "--backend", "cpu", "--out", "OUT"],
    );
    dir
}

/// A GPU adapter (lavapipe counts); `None` after saying the test is skipped, which is
/// allowed only when `RAILSWEEP_REQUIRE_GPU` is unset.
fn gpu_or_skip(test: &str) -> Option<railsweep::engine::gpu::GpuContext> {
    let ctx = acquire(AdapterChoice::Any).expect("querying adapters");
    if ctx.is_none() {
        if std::env::var_os("RAILSWEEP_REQUIRE_GPU").is_some() {
            panic!("{test}: RAILSWEEP_REQUIRE_GPU is set but no GPU adapter was found (install mesa-vulkan-drivers)");
        }
        crate::backends::skipped(test);
    }
    ctx
}

fn names(dir: &Dir) -> Vec<String> {
    railsweep::map::map_files(&dir.join("OUT"))
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect()
}

#[test]
fn render_redraws_a_result_and_draws_new_maps() {
    let dir = tiny_result();
    let maps = assert_maps(&dir.join("OUT"));
    assert_eq!(
        names(&dir),
        [
            "01-peak_y-wheel.conicity-primary.kx.png",
            "02-growth_rate-wheel.conicity-primary.kx.png"
        ]
    );
    let before: Vec<Vec<u8>> = maps.iter().map(|p| std::fs::read(p).unwrap()).collect();
    // Every map again, on the CPU: the same bytes as `run` drew.
    let out = ok_in(&dir, &["render", "OUT", "--backend", "cpu"]);
    assert!(out.contains("cells of the maps drawn by the CPU"), "{out}");
    for (p, b) in maps.iter().zip(&before) {
        assert!(std::fs::read(p).unwrap() == *b, "{} changed", p.display());
    }
    // One map, another colormap and size: only it changes.
    ok_in(
        &dir,
        &[
            "render",
            "OUT",
            "--map",
            "2",
            "--colormap",
            "cividis",
            "--size",
            "640x480",
            "--backend",
            "cpu",
        ],
    );
    assert!(std::fs::read(&maps[0]).unwrap() == before[0]);
    assert!(std::fs::read(&maps[1]).unwrap() != before[1]);
    // A new map of another metric, as a line plot over conicity, one line per stiffness.
    ok_in(
        &dir,
        &[
            "render",
            "OUT",
            "--metric",
            "rms_y",
            "--x",
            "wheel.conicity",
            "--panels",
            "primary.kx",
            "--backend",
            "cpu",
        ],
    );
    assert_eq!(names(&dir).len(), 3);
    assert_eq!(names(&dir)[2], "03-rms_y-wheel.conicity.png");
    let index = dir.read("OUT/index.html");
    assert!(index.contains("03-rms_y-wheel.conicity.png"), "{index}");
    assert!(index.contains("rms_y"), "{index}");
    assert_maps(&dir.join("OUT"));
}

/// Regression (the review of 2026-12-25: `index.html` named the build that computed a
/// result without the `, modified` that its manifest and its maps' text chunks carry):
/// the page names the build as the maps' `railsweep.computed_by` does.
#[test]
fn regression_the_index_page_names_a_modified_build_as_its_maps_do() {
    let dir = tiny_result();
    // As if computed from a working tree that differed from its commit.
    // (Unchanged where this build is itself modified.)
    let dirty = dir.read("OUT/manifest.json").replacen(
        "\"commit_dirty\": \"false\"",
        "\"commit_dirty\": \"true\"",
        1,
    );
    dir.write("OUT/manifest.json", &dirty);
    assert!(dir
        .read("OUT/manifest.json")
        .contains("\"commit_dirty\": \"true\""));
    ok_in(&dir, &["render", "OUT", "--backend", "cpu"]);
    let map = &railsweep::map::map_files(&dir.join("OUT"))[0];
    let text = railsweep::map::png_text(map).unwrap();
    let computed_by = &text
        .iter()
        .find(|(k, _)| k == "railsweep.computed_by")
        .unwrap()
        .1;
    assert!(computed_by.ends_with(", modified)"), "{computed_by}");
    let index = dir.read("OUT/index.html");
    // The page's row "railsweep" gives the version and commit after its name.
    let build = computed_by.trim_start_matches("railsweep ");
    assert!(index.contains(build), "{build} not on the page");
}

#[test]
fn render_refuses_bad_input_with_exit_2() {
    let dir = tiny_result();
    let cases: &[(&[&str], &[&str])] = &[
        (
            &["render", "OUT", "--metric", "peak"],
            &["--metric peak", "peak_y"],
        ),
        (
            &["render", "OUT", "--metric", "rms_y", "--x", "wheel.radius"],
            &["--x wheel.radius", "wheel.conicity"],
        ),
        (
            &["render", "OUT", "--size", "10x10"],
            &["--size 10x10", "64"],
        ),
        (&["render", "OUT", "--map", "3"], &["--map 3", "2 maps"]),
        (
            &["render", "OUT", "--x", "wheel.conicity"],
            &["--x", "--metric"],
        ),
        (&["render", "OUT", "--colormap", "jet"], &["jet", "viridis"]),
        (
            &[
                "render",
                "OUT",
                "--metric",
                "rms_y",
                "--at",
                "primary.kx=3 MN/m",
            ],
            &["--at", "1 MN/m"],
        ),
        (
            &[
                "render",
                "OUT",
                "--metric",
                "rms_y",
                "--contour",
                "120 km/h",
            ],
            &["--contour 120 km/h"],
        ),
        (
            &["render", "nowhere"],
            &["nowhere", "not a finished railsweep result"],
        ),
    ];
    for (args, needles) in cases {
        let before = std::fs::read(dir.join("OUT/index.html")).unwrap();
        let o = dir.railsweep(args);
        let err = crate::cli::stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        for n in *needles {
            assert!(
                err.contains(n),
                "{args:?}: stderr does not mention {n:?}: {err}"
            );
        }
        assert_eq!(
            std::fs::read(dir.join("OUT/index.html")).unwrap(),
            before,
            "{args:?} wrote"
        );
        assert_eq!(names(&dir).len(), 2, "{args:?} drew a map");
    }
}

/// Maps whose cells exercise every branch of the data layer: a fresh random field
/// (seed printed), empty and hatched cells, a single-valued panel, the diverging map,
/// widths that are no multiple of 64 pixels (the readback's 256-byte row padding), and
/// tiles smaller than the box.
#[test]
fn gpu_and_cpu_draw_the_same_pixels() {
    let test = "maps::gpu_and_cpu_draw_the_same_pixels";
    let Some(ctx) = gpu_or_skip(test) else {
        return;
    };
    let seed = railsweep::consistency::fresh_seed();
    println!("seed {seed}, adapter {}", ctx.info.name);
    let mut renderer = MapRenderer::new(&ctx);
    let report = compare_painters(&ctx, &mut renderer, seed).unwrap();
    println!("{report}");
    // Integer-only kernel arithmetic: identical on any device, not merely within the
    // one level per channel `railsweep check` allows a hardware GPU.
    assert!(report.identical(), "seed {seed}: {report}");
    assert_eq!(report.maps, 4);
}

/// The large map through both painters: 4096 x 4096 cells (16.7 M variants, a
/// random field with empty and hatched cells and a contour) into a 1200 x 900 picture,
/// pixel for pixel; the cell codes (4 bytes a cell, 67 MB) go to the device in one
/// storage buffer.
#[test]
fn a_4096_by_4096_cell_map_draws_the_same_pixels_on_the_gpu() {
    let test = "maps::a_4096_by_4096_cell_map_draws_the_same_pixels_on_the_gpu";
    let Some(ctx) = gpu_or_skip(test) else {
        return;
    };
    let seed = railsweep::consistency::fresh_seed();
    println!("seed {seed}");
    let n = 4096;
    let mut rng = railsweep::consistency::SplitMix64(seed);
    let mut values = Vec::with_capacity(n * n);
    let mut flags = vec![0u8; n * n];
    for iy in 0..n {
        for ix in 0..n {
            let r = rng.unit();
            values.push(if r < 0.01 {
                f64::NAN
            } else {
                (ix as f64 - 2048.0).hypot(iy as f64 - 1500.0) + 50.0 * r
            });
            if r < 0.0025 {
                flags[iy * n + ix] = FLAG_DIVERGED;
            } else if r < 0.005 {
                flags[iy * n + ix] = FLAG_HATCH_BACK;
            }
        }
    }
    let mut heat = Heatmap::new(
        HeatAxis::new("x", (0..n).map(|i| i as f64).collect()),
        HeatAxis::new("y", (0..n).map(|i| i as f64).collect()),
        Vec::new(),
    );
    heat.panels = vec![HeatPanel {
        title: String::new(),
        values,
        flags,
        boundary: Vec::new(),
    }];
    heat.contours = vec![ContourLevel {
        value: 1000.0,
        label: "1000".into(),
        ticks: None,
    }];
    heat.width = 1200;
    heat.height = 900;
    let renderer = MapRenderer::new(&ctx);
    let cpu = heat.render_on(&Painter::Cpu).unwrap();
    let gpu = heat
        .render_on(&Painter::Gpu {
            renderer: &renderer,
            ctx: &ctx,
        })
        .unwrap();
    let differ = cpu
        .rgba
        .chunks_exact(4)
        .zip(gpu.rgba.chunks_exact(4))
        .filter(|(a, b)| a != b)
        .count();
    assert_eq!(differ, 0, "seed {seed}: {differ} pixels differ");
}

/// `render --backend gpu` draws the bytes `--backend cpu` draws.
#[test]
fn render_on_the_gpu_writes_the_cpu_bytes() {
    let test = "maps::render_on_the_gpu_writes_the_cpu_bytes";
    if gpu_or_skip(test).is_none() {
        return;
    }
    let dir = tiny_result();
    let cpu: Vec<Vec<u8>> = railsweep::map::map_files(&dir.join("OUT"))
        .iter()
        .map(|p| std::fs::read(p).unwrap())
        .collect();
    let out = ok_in(&dir, &["render", "OUT", "--backend", "gpu"]);
    assert!(out.contains("cells of the maps drawn by the GPU"), "{out}");
    let gpu: Vec<Vec<u8>> = railsweep::map::map_files(&dir.join("OUT"))
        .iter()
        .map(|p| std::fs::read(p).unwrap())
        .collect();
    assert_eq!(cpu.len(), gpu.len());
    for (k, (a, b)) in cpu.iter().zip(&gpu).enumerate() {
        assert!(a == b, "map {} differs between the CPU and the GPU", k + 1);
    }
}

/// `[[map]]` tables are checked before the run: exit 2, nothing written, the error names
/// the file, its line, the key and a fix.
#[test]
fn map_tables_are_checked_before_the_run() {
    let cases: &[(&str, &[&str])] = &[
        (
            "metric = \"peak\"",
            &[
                "sweep.toml:",
                "map[0].metric",
                "`peak` is not a metric",
                "did you mean `peak_y`?",
            ],
        ),
        (
            "metric = \"rms_y\"\nx = \"wheel.radius\"",
            &["map[0].x", "not swept", "wheel.conicity"],
        ),
        (
            "metric = \"rms_y\"\nothers = \"median\"",
            &["map[0].others", "median", "slice"],
        ),
        (
            "metric = \"rms_y\"\ncolormap = \"jet\"",
            &["map[0].colormap", "jet", "viridis"],
        ),
        (
            "metric = \"rms_y\"\ncontour = [\"120 km/h\"]",
            &["map[0].contour[0]", "km/h"],
        ),
        (
            "metric = \"rms_y\"\nat = { \"primary.kx\" = \"3 MN/m\" }",
            &["map[0].at", "3 MN/m", "not one of the axis's values"],
        ),
        // The defaults filled in: x is wheel.conicity, so panels may not take it.
        (
            "metric = \"rms_y\"\npanels = \"wheel.conicity\"\ny = \"primary.kx\"",
            &["map[0]", "y but no x"],
        ),
        (
            "metric = \"rms_y\"\nx = \"primary.kx\"\npanels = \"primary.kx\"",
            &["map[0]", "`primary.kx` is both x and panels"],
        ),
        (
            "metric = \"rms_y\"\nat = { \"wheel.conicity\" = 0.05 }",
            &["map[0]", "`at` fixes `wheel.conicity`, which the map shows"],
        ),
        (
            "metric = \"rms_y\"\nshade = 1",
            &["map[0].shade", "unknown key"],
        ),
    ];
    for (body, needles) in cases {
        let dir = Dir::new();
        let mut lines: Vec<&str> = TINY_SWEEP.lines().collect();
        assert_eq!(lines[5], "");
        let table = format!("[[map]]\n{body}");
        lines[5] = &table;
        dir.write("sweep.toml", &(lines.join("\n") + "\n"));
        dir.assert_usage_error(&["run", "sweep.toml", "--out", "OUT"], "OUT", needles);
    }
}

/// `variants.csv` of `dir/OUT` rewritten with its metric columns (after `index` and the
/// two axes) taken in the order `pick` gives from the header's names (columns it leaves
/// out are dropped), as another build of railsweep could have written it.
fn rewrite_columns(dir: &Dir, pick: impl Fn(&[String]) -> Vec<usize>) {
    let path = dir.join("OUT/variants.csv");
    let mut r = csv::Reader::from_path(&path).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let order: Vec<usize> = (0..3)
        .chain(pick(&header[3..]).into_iter().map(|k| k + 3))
        .collect();
    let mut w = csv::Writer::from_path(path.with_extension("new")).unwrap();
    w.write_record(order.iter().map(|&k| header[k].as_str()))
        .unwrap();
    for rec in r.records() {
        let rec = rec.unwrap();
        w.write_record(order.iter().map(|&k| rec.get(k).unwrap_or("")))
            .unwrap();
    }
    w.flush().unwrap();
    std::fs::rename(path.with_extension("new"), &path).unwrap();
}

/// Every file of `dir/OUT/maps/` with its bytes, in name order.
fn maps_and_bytes(dir: &Dir) -> Vec<(std::path::PathBuf, Vec<u8>)> {
    railsweep::map::map_files(&dir.join("OUT"))
        .into_iter()
        .map(|p| {
            let b = std::fs::read(&p).unwrap();
            (p, b)
        })
        .collect()
}

/// Regression (2026-12-25): `render --metric rate_spread` of a result computed before
/// the column existed drew a map that was all "no value (decaying, growing)", and the
/// cells were read by their place in today's column table, so a column added before
/// others would have shifted every later one of an older result onto the wrong metric.
/// The header now finds each column by name and unit: a result whose columns stand in
/// another order draws the same maps, byte for byte, and a map of a column the result
/// does not have is refused before anything is drawn (exit 2), naming the column, the
/// build that computed the result and what to do.
#[test]
fn regression_an_older_result_s_columns_are_read_by_name_and_a_missing_one_is_refused() {
    let dir = tiny_result();
    let before = maps_and_bytes(&dir);
    assert_eq!(before.len(), 2, "peak_y and growth_rate");
    let named = |h: &[String], n: &str| {
        h.iter()
            .position(|c| c.starts_with(&format!("{n} [")))
            .unwrap()
    };
    // The metric columns reversed: what the maps read (status, peak_y, growth_rate,
    // unstable) all stand elsewhere.
    rewrite_columns(&dir, |h| {
        let order: Vec<usize> = (0..h.len()).rev().collect();
        assert_ne!(order[0], named(h, "status"));
        order
    });
    ok_in(&dir, &["render", "OUT", "--backend", "cpu"]);
    assert!(
        maps_and_bytes(&dir) == before,
        "the same maps from columns in another order"
    );
    // Without rate_spread (as written before it existed).
    rewrite_columns(&dir, |h| {
        (0..h.len())
            .filter(|&k| k != named(h, "rate_spread"))
            .collect()
    });
    let index = std::fs::read(dir.join("OUT/index.html")).unwrap();
    let o = dir.railsweep(&["render", "OUT", "--metric", "rate_spread"]);
    let err = crate::cli::stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    for needle in [
        "OUT/variants.csv",
        "no column `rate_spread [1/s]`",
        "computed by railsweep",
        "--force",
        "peak_y",
    ] {
        assert!(err.contains(needle), "{needle:?} not in: {err}");
    }
    assert!(maps_and_bytes(&dir) == before, "nothing drawn");
    assert!(std::fs::read(dir.join("OUT/index.html")).unwrap() == index);
    // Its other columns still map.
    ok_in(&dir, &["render", "OUT", "--backend", "cpu"]);
    assert!(maps_and_bytes(&dir) == before);
    ok_in(
        &dir,
        &["render", "OUT", "--metric", "rms_y", "--backend", "cpu"],
    );
    assert_eq!(maps_and_bytes(&dir).len(), 3);
}
