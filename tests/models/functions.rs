// The functions asin ... hypot, powf with an integral exponent, constants, a derived
// parameter and helpers, with their derivatives, in every output.
model! {
    //! The math library and the model's own constants and helpers.
    name = functions;

    const half_pi = pi / 2.0;

    /// Ratio
    state r: "1" = 0.3 in -0.9..=0.9;
    /// Angle
    state th: "rad" = 0.2 in -1.0..=1.0;

    /// Command
    input w: "1" = 0.0 in -1.0..=1.0;

    /// Gain
    param k: "1" = 2.0;
    /// Derived gain
    param k2: "1" = k * k + e;

    fn sq(t) = t * t;
    fn blend(a, b) = a.hypot(b) + a.atan() * k2;

    der r = -k * r + w * r.acos() + sq(th).asin() * 0.1 + r.powf(3.0);
    der th = blend(r, th) - th.sinh() * th.cosh() / half_pi + th.cbrt() * r.powf(2.5 - 0.5 * r);

    /// Ratio
    output y: "1" = r;

    /// The vector field.
    fn field = vector_field();
    /// Its Jacobian.
    fn jac = jacobian(vector_field, [x, u]);
    /// A Hessian.
    fn hess = hessian(der(th), [r, th]);
    /// y' = f + G u
    fn f_g = io_linearization([y], [1]);
}
