// Mirrors src/physics/contact.rs function for function (see its doc for the equations).
struct Kinematics { y_r: f32, psi_r: f32, psi: f32, vy: f32, vy_r: f32, vpsi: f32, w_l: f32, w_r: f32, kappa: f32 }
struct Creepages { xi_x_l: f32, xi_x_r: f32, xi_y: f32, xi_sp: f32 }
struct WheelForces { fx: f32, fy: f32, mz: f32 }
struct WheelsetContact {
    fy: f32, mz: f32, torque_l: f32, torque_r: f32,
    left: WheelForces, right: WheelForces, flange: f32, creep: Creepages,
}

fn creepages(k: Kinematics) -> Creepages {
    var yaw = mul(k.vpsi, V.inv_v);
    if (U.has_track != 0u) {
        yaw = add(yaw, k.kappa);
    }
    let by = mul(V.b, yaw);
    let rr = mul(V.lam_r0, k.y_r);
    var xi_x_l = sub(-by, rr);
    var xi_x_r = add(by, rr);
    if (U.wheelset != 0u) {
        xi_x_l = sub(xi_x_l, mul(V.r0_v, k.w_l));
        xi_x_r = sub(xi_x_r, mul(V.r0_v, k.w_r));
    }
    var xi_y = sub(mul(k.vy, V.inv_v), k.psi);
    if (has_term(TERM_ROLL)) {
        xi_y = add(xi_y, mul(V.eps_roll, mul(k.vy_r, V.inv_v)));
    }
    return Creepages(xi_x_l, xi_x_r, xi_y, yaw);
}

// 1/3 and 1/27 rounded to f32, written with enough digits to round-trip.
const THIRD: f32 = 0.333333343;
const NINTH_THIRD: f32 = 0.0370370373;

fn saturation(u: f32) -> f32 {
    let poly = sub(1.0, mul(u, sub(THIRD, mul(u, NINTH_THIRD))));
    return sel_lt(u, 3.0, poly, div(1.0, u));
}

fn wheel_forces(xi_x: f32, xi_y: f32, xi_sp: f32) -> WheelForces {
    let spin = has_term(TERM_SPIN_CREEP);
    let fx = -mul(V.f11, xi_x);
    var fy = -mul(V.f22, xi_y);
    var mz = 0.0;
    if (spin) {
        fy = sub(fy, mul(V.f23, xi_sp));
        mz = sub(mul(V.f23, xi_y), mul(V.f33, xi_sp));
    }
    if (U.saturated != 0u) {
        let u = mul(sqrt_q(add(mul(fx, fx), mul(fy, fy))), V.inv_mu_n);
        let eps = saturation(u);
        if (spin) {
            mz = mul(mz, eps);
        }
        return WheelForces(mul(fx, eps), mul(fy, eps), mz);
    }
    return WheelForces(fx, fy, mz);
}

fn flange_force(y_r: f32) -> f32 {
    let over = add(rmax(sub(y_r, V.flange_delta), 0.0), rmin(add(y_r, V.flange_delta), 0.0));
    return -mul(V.flange_k, over);
}

fn wheelset_contact(k: Kinematics) -> WheelsetContact {
    let cr = creepages(k);
    let left = wheel_forces(cr.xi_x_l, cr.xi_y, cr.xi_sp);
    let right = wheel_forces(cr.xi_x_r, cr.xi_y, cr.xi_sp);
    var f_flange = 0.0;
    if (U.flange != 0u) {
        f_flange = flange_force(k.y_r);
    }
    var fy = add(left.fy, right.fy);
    if (has_term(TERM_GRAVITY)) {
        fy = sub(fy, mul(V.k_grav_y, k.y_r));
    }
    if (U.flange != 0u) {
        fy = add(fy, f_flange);
    }
    var mz = mul(V.b, sub(right.fx, left.fx));
    if (has_term(TERM_SPIN_CREEP)) {
        mz = add(add(mz, left.mz), right.mz);
    }
    if (has_term(TERM_GRAVITY)) {
        mz = add(mz, mul(V.k_grav_psi, k.psi_r));
    }
    if (has_term(TERM_GYRO)) {
        mz = sub(mz, mul(V.gyro, k.vy_r));
    }
    var torque_l = 0.0;
    var torque_r = 0.0;
    if (U.wheelset != 0u) {
        torque_l = -mul(V.r0, left.fx);
        torque_r = -mul(V.r0, right.fx);
    }
    return WheelsetContact(fy, mz, torque_l, torque_r, left, right, f_flange, cr);
}

fn frictional_power(f: WheelForces, xi_x: f32, cr: Creepages) -> f32 {
    var w = add(mul(f.fx, xi_x), mul(f.fy, cr.xi_y));
    if (has_term(TERM_SPIN_CREEP)) {
        w = add(w, mul(f.mz, cr.xi_sp));
    }
    return -mul(V.v, w);
}
