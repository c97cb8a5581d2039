// Names close to those of emitted items but not the same: all must compile.
model! {
    //! Names near the emitted ones.
    name = names;

    /// A state named like a Rust type
    state Params2: "1" = 0.0;
    /// A state named like a C keyword would be
    state len: "1" = 0.0;

    /// Input
    input eval: "1" = 0.0;

    /// A parameter named like a method of Params
    param values: "1" = 1.0;
    /// A parameter named like its constant
    param NOMINAL: "1" = 2.0;
    /// A parameter named like a temporary
    param t0: "1" = 3.0;
    /// A parameter named like the parameter struct argument
    param p: "1" = 4.0;

    der Params2 = -values * Params2 + NOMINAL * len.sin() + t0 * p + eval;
    der len = Params2;

    /// Output
    output y: "1" = len;

    /// A function named like a field of the function table
    fn name = vector_field();
    /// Another
    fn doc = jacobian(vector_field, [x, u]);
    /// Another
    fn shape = io_linearization([y], [2]);
    /// Named like a math function
    fn sin = gradient(der(Params2), [len, t0]);
    /// Named like an iterator method
    fn iter = lie_derivative(len, 1);
}
