//! CPU-only shader checks: naga validates every file in shaders/ (each with the files it
//! depends on), and the buffer layouts agree between Rust and WGSL.

use railsweep::engine::gpu::{shader_source, Arithmetic, SHADERS};
use railsweep::engine::layout::{GpuVehicle, Uniforms};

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
fn every_shader_file_validates_with_its_dependencies() {
    for arith in [Arithmetic::Exact, Arithmetic::Fast] {
        for (name, _) in SHADERS {
            validate(&shader_source(arith, Some(name)), name);
        }
    }
    // and nothing in shaders/ is left out of the list
    let mut on_disk: Vec<String> =
        std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/shaders"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".wgsl"))
            .collect();
    on_disk.sort();
    let mut listed: Vec<String> = SHADERS.iter().map(|(n, _)| n.to_string()).collect();
    listed.extend([
        "fence_exact.wgsl".to_string(),
        "fence_fast.wgsl".to_string(),
    ]);
    listed.sort();
    assert_eq!(on_disk, listed);
}

fn struct_layout(module: &naga::Module, name: &str) -> (u32, Vec<(String, u32)>) {
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    for (handle, ty) in module.types.iter() {
        if ty.name.as_deref() == Some(name) {
            if let naga::TypeInner::Struct { members, span } = &ty.inner {
                let _ = handle;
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

macro_rules! offsets {
    ($ty:ty, $($field:ident),* $(,)?) => {
        vec![$((stringify!($field).to_string(), std::mem::offset_of!($ty, $field) as u32)),*]
    };
}

#[test]
fn gpu_vehicle_layout_matches_rust() {
    let module = validate(&shader_source(Arithmetic::Exact, None), "full module");
    let (size, members) = struct_layout(&module, "GpuVehicle");
    assert_eq!(size as usize, std::mem::size_of::<GpuVehicle>());
    let rust = offsets!(
        GpuVehicle,
        v,
        v2,
        g,
        b,
        r0,
        lam_r0,
        r0_v,
        inv_v,
        f11,
        f22,
        f23,
        f33,
        eps_roll,
        inv_mu_n,
        k_grav_y,
        k_grav_psi,
        gyro,
        flange_k,
        flange_delta,
        c_k,
        c_d,
        c_inv_d,
        c_inv_k,
        c_d_is_zero,
        c_stick,
        c_slip,
        s_entry,
        s_arc,
        s_exit,
        s_end,
        kappa0,
        cant0,
        inv_l_entry,
        inv_l_exit,
        irr_start,
        irr_inv_len,
        irr_amp16,
        irr_slope32,
        ws_m,
        ws_i,
        ws_inv_m,
        ws_inv_i,
        inv_i_wheel,
        fr_m,
        fr_i,
        fr_inv_m,
        fr_inv_i,
        cb_m,
        cb_i,
        cb_inv_m,
        cb_inv_i,
        p_ky,
        p_cy,
        p_kpsi,
        p_cpsi,
        s_ky,
        s_cy,
        s_kpsi,
        s_cpsi,
        x_ws,
        a_ws,
        ha2_ws,
        x_fr,
        a_fr,
        ha2_fr,
        max_lateral,
        inv_wheel_load,
        dt,
        half_dt,
        dt6
    );
    assert_eq!(members, rust);
}

#[test]
fn uniforms_layout_matches_rust() {
    let module = validate(&shader_source(Arithmetic::Exact, None), "full module");
    let (size, members) = struct_layout(&module, "Uniforms");
    assert_eq!(size as usize, std::mem::size_of::<Uniforms>());
    let offs: Vec<u32> = members.iter().map(|m| m.1).collect();
    let rust = [
        std::mem::offset_of!(Uniforms, n),
        std::mem::offset_of!(Uniforms, step0),
        std::mem::offset_of!(Uniforms, nsteps),
        std::mem::offset_of!(Uniforms, window_start),
        std::mem::offset_of!(Uniforms, threshold),
        std::mem::offset_of!(Uniforms, zero),
        std::mem::offset_of!(Uniforms, n_ws),
        std::mem::offset_of!(Uniforms, n_fr),
        std::mem::offset_of!(Uniforms, has_cb),
        std::mem::offset_of!(Uniforms, wheelset),
        std::mem::offset_of!(Uniforms, saturated),
        std::mem::offset_of!(Uniforms, flange),
    ];
    for (i, r) in rust.iter().enumerate() {
        assert_eq!(offs[i] as usize, *r, "member {}", members[i].0);
    }
    // ws_parent[4] and fr_parent[2] are scalars ws_parent0..3, fr_parent0..1 in WGSL
    let wp = std::mem::offset_of!(Uniforms, ws_parent) as u32;
    let fp = std::mem::offset_of!(Uniforms, fr_parent) as u32;
    for k in 0..4u32 {
        assert_eq!(
            members[12 + k as usize],
            (format!("ws_parent{k}"), wp + 4 * k)
        );
    }
    for k in 0..2u32 {
        assert_eq!(
            members[16 + k as usize],
            (format!("fr_parent{k}"), fp + 4 * k)
        );
    }
    let tail = [
        ("has_track", std::mem::offset_of!(Uniforms, has_track)),
        ("terms", std::mem::offset_of!(Uniforms, terms)),
        ("active_lo", std::mem::offset_of!(Uniforms, active)),
        ("active_hi", std::mem::offset_of!(Uniforms, active) + 4),
        (
            "verdict_start",
            std::mem::offset_of!(Uniforms, verdict_start),
        ),
        ("verdict_len", std::mem::offset_of!(Uniforms, verdict_len)),
    ];
    assert_eq!(members.len(), 18 + tail.len());
    for (k, (name, off)) in tail.iter().enumerate() {
        assert_eq!(members[18 + k], (name.to_string(), *off as u32));
    }
}

/// The `TERM_*` bits of `layout.wgsl` are the ones `Uniforms::term_bits` sets.
#[test]
fn term_bits_agree_between_rust_and_wgsl() {
    let src = shader_source(Arithmetic::Exact, Some("layout.wgsl"));
    let module = validate(&src, "layout.wgsl");
    let wgsl = |name: &str| -> u32 {
        let (_, c) = module
            .constants
            .iter()
            .find(|(_, c)| c.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("{name} missing from layout.wgsl"));
        match module.global_expressions[c.init] {
            naga::Expression::Literal(naga::Literal::U32(v)) => v,
            ref e => panic!("{name}: not a u32 literal: {e:?}"),
        }
    };
    let rust = [
        ("TERM_GRAVITY", Uniforms::TERM_GRAVITY),
        ("TERM_SPIN_CREEP", Uniforms::TERM_SPIN_CREEP),
        ("TERM_ROLL", Uniforms::TERM_ROLL),
        ("TERM_GYRO", Uniforms::TERM_GYRO),
        ("TERM_DAMPING", Uniforms::TERM_DAMPING),
    ];
    let mut all = 0;
    for (name, bit) in rust {
        assert_eq!(wgsl(name), bit, "{name}");
        assert_eq!(bit.count_ones(), 1, "{name}");
        assert_eq!(all & bit, 0, "{name} overlaps another bit");
        all |= bit;
    }
    use railsweep::physics::vehicle::Terms;
    assert_eq!(Uniforms::term_bits(&Terms::ALL), all);
    let none = Terms {
        gravity: false,
        spin_creep: false,
        roll: false,
        gyro: false,
        damping: false,
    };
    assert_eq!(Uniforms::term_bits(&none), 0);
}
