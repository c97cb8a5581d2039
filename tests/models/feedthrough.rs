// Outputs with a direct input term: relative degree 0.
model! {
    //! A first-order lag observed with a direct feedthrough.
    name = feedthrough;

    /// Lag state
    state a: "1" = 0.0 in -1.0..1.0;
    /// Integrator
    state b: "1" = 0.0 in -1.0..1.0;

    /// Command
    input w: "1" = 0.0 in -1.0..1.0;

    /// Time constant
    param tc: "s" = 0.5;

    der a = (w - a) / tc;
    der b = a;

    /// The lag plus the command
    output y: "1" = a + w;
    /// The integrator
    output z: "1" = b;
    /// The lag's rate, an input term included
    output rate: "1/s" = der(a);

    /// y = f + G u
    fn f_g = io_linearization([y], [0]);
    /// Unequal degrees: y (0) and z (2)
    fn mixed = io_linearization([y, z], [0, 2]);
    /// The rate (0)
    fn f_g_rate = io_linearization([rate], [0]);
}
