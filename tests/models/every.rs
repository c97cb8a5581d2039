// Every function, comparison and derivation of the model language.
model! {
    //! Every construct of the model language.
    name = every;

    /// First
    state a: "1" = 0.7 in 0.1..2.0;
    /// Second
    state b: "1" = -0.3 in -1.0..1.0;
    /// Third
    state c3: "1" = 0.2 in -1.0..1.0;

    /// First input
    input w: "1" = 0.5 in -1.0..1.0;
    /// Second input
    input v: "1" = 0.0 in -1.0..1.0;

    /// Large
    param k: "1" = 1e16;
    /// Two
    param c: "1" = 2.0;

    let s1 = if b < 0.0 { a } else { -b };
    let s2 = if a <= b { 1.0 } else { 2.0 };
    let s3 = if a > 1.0 { a * a } else { a };
    let s4 = if b >= 0.5 { b } else { 0.25 };
    der a = a.sqrt() + a.exp() + a.ln() + b.sin() * b.cos() + b.tan() + b.tanh() + b.abs()
        + a.powf(c) + b.atan2(a) + a.min(b) + a.max(b) + s1 + s2 + s3 + s4 + a.powi(-3) + w / k;
    der b = -(-a * b) - 1.5e-7 * a.powi(5) / (1.0 + b * b) + c3;
    der c3 = -c3 + w * c + v * a;

    /// First
    output ya: "1" = a;
    /// Second
    output yb: "1" = b;

    /// The vector field.
    fn field = vector_field();
    /// Its Jacobian.
    fn jac = jacobian(vector_field, [x, u]);
    /// Rows written out.
    fn jac_rows = jacobian([a * b, der(b)], [a, b, k]);
    /// A gradient.
    fn grad = gradient(der(b), [a, b, c3]);
    /// A Hessian.
    fn hess = hessian(der(a), [a, b]);
    /// A Lie derivative.
    fn lie = lie_derivative(a * b, 2);
    /// y = [a, b]
    fn f_g = io_linearization([ya, yb], [1, 2]);
}
