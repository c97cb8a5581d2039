// Powered descent of a rocket in a vertical plane: the mass flow is the norm of the thrust
// over the exhaust velocity, not affine in the thrust.
model! {
    //! Powered-descent rocket (vertical plane, flat ground).
    name = rocket;

    /// Downrange position
    state px: "m" = 0.0 in -500.0..500.0;
    /// Altitude
    state h: "m" = 1000.0 in 10.0..2000.0;
    /// Downrange velocity
    state vx: "m/s" = 0.0 in -50.0..50.0;
    /// Vertical velocity
    state vh: "m/s" = -50.0 in -100.0..10.0;
    /// Mass
    state mass: "kg" = 1500.0 in 1000.0..2000.0;

    /// Downrange thrust
    input Tx: "N" = 0.0 in -5000.0..5000.0;
    /// Vertical thrust
    input Th: "N" = 15000.0 in 1000.0..25000.0;

    /// Specific impulse
    param Isp: "s" = 300.0;
    /// Standard gravity
    param g0: "m/s^2" = 9.80665;
    /// Local gravity
    param g: "m/s^2" = 3.71;

    der px = vx;
    der h = vh;
    der vx = Tx / mass;
    der vh = Th / mass - g;
    der mass = -(Tx.powi(2) + Th.powi(2)).sqrt() / (Isp * g0);

    /// Downrange position
    output out_px: "m" = px;
    /// Altitude
    output out_h: "m" = h;

    /// The vector field.
    fn field = vector_field();
    /// Its Jacobian.
    fn jac = jacobian(vector_field, [x, u]);
    /// Position: the mass equation is not reached until the third derivative.
    fn f_g = io_linearization([out_px, out_h], [2, 2]);
}
