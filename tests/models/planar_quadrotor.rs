// A planar quadrotor: thrust along the body axis and a torque about the pitch axis.
model! {
    //! Planar quadrotor (vertical plane).
    name = planar_quadrotor;

    /// Horizontal position
    state px: "m" = 0.0 in -5.0..5.0;
    /// Height
    state pz: "m" = 1.0 in 0.0..5.0;
    /// Pitch angle
    state phi: "rad" = 0.0 in -0.5..0.5;
    /// Horizontal velocity
    state vx: "m/s" = 0.0 in -2.0..2.0;
    /// Vertical velocity
    state vz: "m/s" = 0.0 in -2.0..2.0;
    /// Pitch rate
    state omega: "rad/s" = 0.0 in -1.0..1.0;

    /// Total thrust
    input thrust: "N" = 4.905 in 0.0..10.0;
    /// Pitch torque
    input tau: "N m" = 0.0 in -1.0..1.0;

    /// Mass
    param m: "kg" = 0.5;
    /// Pitch inertia
    param I_p: "kg m^2" = 0.01;
    /// Gravity
    param g: "m/s^2" = 9.81;

    der px = vx;
    der pz = vz;
    der phi = omega;
    der vx = -thrust * phi.sin() / m;
    der vz = thrust * phi.cos() / m - g;
    der omega = tau / I_p;

    /// Horizontal position
    output out_x: "m" = px;
    /// Height
    output out_z: "m" = pz;
    /// Pitch
    output out_phi: "rad" = phi;
    /// Vertical acceleration: depends on the thrust directly (relative degree 0)
    output acc_z: "m/s^2" = der(vz);

    /// The vector field.
    fn field = vector_field();
    /// Position and pitch, relative degree 2 each.
    fn f_g = io_linearization([out_x, out_z, out_phi], [2, 2, 2]);
    /// The vertical acceleration: y = f + G u, relative degree 0.
    fn acc = io_linearization([acc_z], [0]);
    /// Mixed degrees: the acceleration and the pitch.
    fn mixed = io_linearization([acc_z, out_phi], [0, 2]);
}
