//! CPU-only checks of the generated kernels: naga validates the kernel of every vehicle
//! shape (so every file of shaders/ that goes into one), the generated structs lay out
//! as the Rust ones, and a snapshot of one small shape keeps changes to the generator
//! visible in review. (That the recorded step computes what the CPU computes is the
//! unit test `engine::kernel::tests::the_recorded_step_is_the_cpu_step_bit_for_bit`.)

use railsweep::engine::gpu::Arithmetic;
use railsweep::engine::kernel::{generate, generate_for, Shape, Target};
use railsweep::engine::layout::{GpuVehicle, Uniforms, FLAT_FIELDS, UNIFORM_FIELDS};
use railsweep::params::Params;

fn validate(src: &str, what: &str) -> naga::Module {
    let module = naga::front::wgsl::parse_str(src)
        .unwrap_or_else(|e| panic!("{what}: {}", e.emit_to_string(src)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("{what}: {e:?}"));
    module
}

#[test]
fn the_generated_kernel_of_every_shape_validates() {
    let mut lines = 0;
    for shape in Shape::all() {
        for arith in [Arithmetic::Exact, Arithmetic::Fast] {
            let k = generate(shape, arith);
            validate(&k.source, &shape.to_string());
            lines = lines.max(k.source.lines().count());
        }
    }
    println!(
        "{} shapes validated; longest kernel {lines} lines",
        Shape::all().count()
    );
    // Every file in shaders/ is part of a kernel (the frame and the two fences) or the
    // map kernel (validated below).
    let mut on_disk: Vec<String> =
        std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/shaders"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".wgsl"))
            .collect();
    on_disk.sort();
    assert_eq!(
        on_disk,
        [
            "fence_exact.wgsl",
            "fence_fast.wgsl",
            "kernel.wgsl",
            "map_cells.wgsl"
        ]
    );
}

/// The map kernel validates, and its `Params` lays out as the Rust struct it is
/// filled from (12 words).
#[test]
fn the_map_kernel_validates() {
    let m = validate(railsweep::render::gpu::SOURCE, "map_cells.wgsl");
    let (size, members) = struct_layout(&m, "Params");
    let rust: Vec<(String, u32)> = railsweep::render::gpu::PARAMS_FIELDS
        .iter()
        .map(|(n, off)| (n.to_string(), *off as u32))
        .collect();
    assert_eq!(members, rust);
    assert_eq!(
        size as usize,
        std::mem::size_of::<railsweep::render::gpu::Params>()
    );
    assert_eq!(size % 16, 0, "a uniform struct of whole 16-byte rows");
    let (size, members) = struct_layout(&m, "Segment");
    let names: Vec<&str> = members.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["ax", "ay", "bx", "by", "len16"]);
    assert_eq!(
        size as usize,
        std::mem::size_of::<railsweep::render::lines::Segment>()
    );
}

/// The kernels baked for one configuration (`kernel::Target::Config`) validate too: for
/// every shape with every switch on, every switch off, and the configurations of a
/// fresh random batch.
#[test]
fn the_baked_kernels_of_a_random_batch_validate() {
    let seed = railsweep::consistency::fresh_seed();
    println!("seed {seed}");
    let mut configs: Vec<_> = Shape::all()
        .flat_map(|s| [s.config(true), s.config(false)])
        .collect();
    for p in railsweep::consistency::random_batch(seed, 40) {
        configs.push(railsweep::physics::config_of(&p));
    }
    configs.sort_by_key(|c| format!("{c:?}"));
    configs.dedup();
    for cfg in &configs {
        let k = generate_for(Target::Config(*cfg), Arithmetic::Exact);
        validate(&k.source, &format!("seed {seed}: {}", k.target));
    }
    println!("{} baked kernels validated", configs.len());
}

fn struct_layout(module: &naga::Module, name: &str) -> (u32, Vec<(String, u32)>) {
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    for (_, ty) in module.types.iter() {
        if ty.name.as_deref() == Some(name) {
            if let naga::TypeInner::Struct { members, span } = &ty.inner {
                return (
                    *span,
                    members
                        .iter()
                        .map(|m| (m.name.clone().unwrap(), m.offset))
                        .collect(),
                );
            }
        }
    }
    panic!("struct {name} not found");
}

#[test]
fn generated_structs_lay_out_as_the_rust_ones() {
    let k = generate(Shape::all().next().unwrap(), Arithmetic::Exact);
    let m = validate(&k.source, "kernel");
    let (size, members) = struct_layout(&m, "GpuVehicle");
    assert_eq!(size as usize, std::mem::size_of::<GpuVehicle>());
    let rust: Vec<(String, u32)> = FLAT_FIELDS
        .iter()
        .map(|(n, _, off)| (n.to_string(), *off as u32))
        .collect();
    assert_eq!(members, rust);
    let (size, members) = struct_layout(&m, "Uniforms");
    assert_eq!(size as usize, std::mem::size_of::<Uniforms>());
    let rust: Vec<(String, u32)> = UNIFORM_FIELDS
        .iter()
        .map(|(n, _, off)| (n.to_string(), *off as u32))
        .collect();
    assert_eq!(members, rust);
}

#[test]
fn snapshot_of_the_suspended_wheelset_kernel() {
    // The generator's output for the smallest shape, kept in the repository: a change to
    // the generator or to the model shows up here as a diff to review. To accept a
    // change: RAILSWEEP_UPDATE_SNAPSHOTS=1 cargo test --release snapshot_of
    let p = railsweep::presets::params("cho-kwak-2012")
        .map(|mut p: Params| {
            p.set_text("vehicle", "wheelset").unwrap();
            p
        })
        .unwrap();
    let cfg = railsweep::physics::config_of(&p);
    let k = generate(Shape::of(&cfg), Arithmetic::Exact);
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/snapshots/kernel-wheelset-solid.wgsl"
    );
    if std::env::var_os("RAILSWEEP_UPDATE_SNAPSHOTS").is_some() {
        std::fs::write(path, &k.source).unwrap();
    }
    let want = std::fs::read_to_string(path).unwrap_or_default();
    if want != k.source {
        let diff = want
            .lines()
            .zip(k.source.lines())
            .enumerate()
            .find(|(_, (a, b))| a != b)
            .map(|(i, (a, b))| {
                format!(
                    "first difference at line {}:\n  was: {a}\n  now: {b}",
                    i + 1
                )
            })
            .unwrap_or_else(|| "the lengths differ".into());
        panic!("the generated kernel changed ({diff}); review it and accept with RAILSWEEP_UPDATE_SNAPSHOTS=1");
    }
}
