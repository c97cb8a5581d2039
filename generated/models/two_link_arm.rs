// A two-link planar arm in a vertical plane, the standard textbook example of a
// manipulator (Spong, Hutchinson and Vidyasagar, "Robot Modeling and Control", 2006,
// section 7.4.1): M(q) q'' + C(q, q') q' + g(q) = tau, with joint-angle outputs of
// relative degree 2. SI units. The 2x2 mass matrix is inverted in closed form below.
//
// This file is read by dynsurf-codegen, not compiled.

model! {
    //! Two-link planar arm under gravity, joint torques as inputs (SI units).
    name = two_link_arm;

    /// Shoulder angle from the horizontal
    state q1: "rad" = 0.3 in -1.2..1.8;
    /// Elbow angle, relative to link 1
    state q2: "rad" = 0.6 in -0.9..2.1;
    /// Shoulder rate
    state dq1: "rad/s" = 0.0 in -3.0..3.0;
    /// Elbow rate
    state dq2: "rad/s" = 0.0 in -3.0..3.0;

    // Nominal torques hold the nominal pose against gravity.
    /// Shoulder torque
    input tau1: "N m" = 17.106773331850903 in -60.0..60.0;
    /// Elbow torque
    input tau2: "N m" = 3.0489968943676096 in -30.0..30.0;

    /// Mass of link 1
    param m1: "kg" = 1.0;
    /// Mass of link 2
    param m2: "kg" = 1.0;
    /// Length of link 1
    param l1: "m" = 1.0;
    /// Distance from the shoulder to the centre of mass of link 1
    param lc1: "m" = 0.5;
    /// Distance from the elbow to the centre of mass of link 2
    param lc2: "m" = 0.5;
    /// Moment of inertia of link 1 about its centre of mass
    param I1: "kg m^2" = 0.0833333333333333;
    /// Moment of inertia of link 2 about its centre of mass
    param I2: "kg m^2" = 0.0833333333333333;
    /// Gravitational acceleration
    param g0: "m/s^2" = 9.81;

    // Mass matrix (symmetric), Coriolis and centrifugal terms, gravity.
    let M11 = m1 * lc1.powi(2) + m2 * (l1.powi(2) + lc2.powi(2) + 2.0 * l1 * lc2 * q2.cos()) + I1 + I2;
    let M12 = m2 * (lc2.powi(2) + l1 * lc2 * q2.cos()) + I2;
    let M22 = m2 * lc2.powi(2) + I2;
    let hc = -m2 * l1 * lc2 * q2.sin();
    let c1 = hc * (2.0 * dq1 * dq2 + dq2.powi(2));
    let c2 = -hc * dq1.powi(2);
    let g1 = (m1 * lc1 + m2 * l1) * g0 * q1.cos() + m2 * lc2 * g0 * (q1 + q2).cos();
    let g2 = m2 * lc2 * g0 * (q1 + q2).cos();
    let r1 = tau1 - c1 - g1;
    let r2 = tau2 - c2 - g2;
    let det = M11 * M22 - M12.powi(2);

    der q1 = dq1;
    der q2 = dq2;
    der dq1 = (M22 * r1 - M12 * r2) / det;
    der dq2 = (M11 * r2 - M12 * r1) / det;

    /// Shoulder angle
    output q1: "rad" = q1;
    /// Elbow angle
    output q2: "rad" = q2;

    /// The vector field x' = F(x, u).
    fn dynamics = vector_field();
    /// Jacobian of the vector field: rows are state derivatives, columns the states then the inputs.
    fn dynamics_jacobian = jacobian(vector_field, [x, u]);
    /// Input-output linearization of y = [q1, q2]: y'' = f(x) + G(x) u (G is the inverse mass matrix).
    fn f_g = io_linearization([q1, q2], [2, 2]);

    // Control facts, for the controllers (a line left out takes its default).
    // A trim holds a pose at rest: the torques are solved from dq1' = dq2' = 0.
    control trim_unknowns = [tau1, tau2];
    control trim_balance = [dq1, dq2];
    // A run stops when a joint turns half a turn either way (the model holds for any angle;
    // this catches a run that spins) or a rate leaves 10 rad/s (about three times the envelope).
    control limits = [q1 = -pi..pi, q2 = -pi..pi, dq1 = -10.0..10.0, dq2 = -10.0..10.0];
    // A campaign's default: +-10 % on the link masses and inertias, +-5 % on the centre-of-mass
    // distances, +-20 % on the forearm's mass (an unknown payload); l1 and g0 are known.
    control spread = [m1 = 0.1, m2 = 0.2, lc1 = 0.05, lc2 = 0.05, I1 = 0.1, I2 = 0.1];
    // A scenario's disturbance is a torque on the shoulder joint.
    control disturbance = tau1;
    // The `step` scenarios: arm-step's move and bandwidth.
    control step = [q1 = 0.5, q2 = -0.4];
    control bandwidth = 2.0;
}
