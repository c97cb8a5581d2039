// A cart-pole: a pendulum on a cart pushed by a horizontal force (frictionless).
model! {
    //! Cart-pole on a frictionless track.
    name = cart_pole;

    /// Cart position
    state pos: "m" = 0.0 in -2.0..2.0;
    /// Pole angle from upright
    state theta: "rad" = 0.1 in -0.5..0.5;
    /// Cart velocity
    state vel: "m/s" = 0.0 in -1.0..1.0;
    /// Pole rate
    state omega: "rad/s" = 0.0 in -1.0..1.0;

    /// Force on the cart
    input force: "N" = 0.0 in -10.0..10.0;

    /// Cart mass
    param m_c: "kg" = 1.0;
    /// Pole mass
    param m_p: "kg" = 0.1;
    /// Pole half-length
    param l: "m" = 0.5;
    /// Gravity
    param g: "m/s^2" = 9.81;

    let s = theta.sin();
    let c = theta.cos();
    let den = m_c + m_p * s.powi(2);
    der pos = vel;
    der theta = omega;
    der vel = (force + m_p * s * (l * omega.powi(2) + g * c)) / den;
    der omega = (-force * c - m_p * l * omega.powi(2) * c * s - (m_c + m_p) * g * s) / (l * den);

    /// Cart position
    output y: "m" = pos;
    /// Pole angle
    output angle: "rad" = theta;

    /// The vector field.
    fn field = vector_field();
    /// Its Jacobian.
    fn jac = jacobian(vector_field, [x, u]);
    /// y'' = f + G u
    fn f_g = io_linearization([y], [2]);
    /// angle'' = f + G u
    fn f_g_angle = io_linearization([angle], [2]);
}
