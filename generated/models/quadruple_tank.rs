// The quadruple-tank process, the standard laboratory example of a multivariable plant
// (K. H. Johansson, "The quadruple-tank process: a multivariable laboratory process with
// an adjustable zero", IEEE Transactions on Control Systems Technology 8(3), 2000): two
// pumps fill four tanks through two three-way valves; the lower tanks' levels are the
// outputs, of relative degree 1. The values are the paper's minimum-phase setting P-
// (gamma1 + gamma2 > 1), in its units: cm, s, V.
//
// The third built-in model; it is controlled from this file alone (its `control` lines):
// no Rust was written for it.
//
// This file is read by dynsurf-codegen, not compiled.

model! {
    //! Quadruple-tank process (Johansson 2000), minimum-phase setting, levels in cm.
    name = quadruple_tank;

    /// Level of lower tank 1
    state h1: "cm" = 12.4 in 2.0..20.0;
    /// Level of lower tank 2
    state h2: "cm" = 12.7 in 2.0..20.0;
    /// Level of upper tank 3
    state h3: "cm" = 1.5919485907062878 in 0.2..20.0;
    /// Level of upper tank 4
    state h4: "cm" = 1.4550955373467345 in 0.2..20.0;

    // The nominal voltages hold the nominal levels.
    /// Voltage of pump 1
    input v1: "V" = 3.04862932871055 in 0.0..10.0;
    /// Voltage of pump 2
    input v2: "V" = 2.961198844799501 in 0.0..10.0;

    /// Cross-section of tank 1
    param A1: "cm^2" = 28.0;
    /// Cross-section of tank 2
    param A2: "cm^2" = 32.0;
    /// Cross-section of tank 3
    param A3: "cm^2" = 28.0;
    /// Cross-section of tank 4
    param A4: "cm^2" = 32.0;
    /// Outlet of tank 1
    param a1: "cm^2" = 0.071;
    /// Outlet of tank 2
    param a2: "cm^2" = 0.057;
    /// Outlet of tank 3
    param a3: "cm^2" = 0.071;
    /// Outlet of tank 4
    param a4: "cm^2" = 0.057;
    /// Flow of pump 1 per volt
    param k1: "cm^3/(V s)" = 3.33;
    /// Flow of pump 2 per volt
    param k2: "cm^3/(V s)" = 3.35;
    /// Share of pump 1's flow into tank 1 (the rest fills tank 4)
    param gamma1: "1" = 0.7;
    /// Share of pump 2's flow into tank 2 (the rest fills tank 3)
    param gamma2: "1" = 0.6;
    /// Gravitational acceleration
    param g0: "cm/s^2" = 981.0;

    // Torricelli's law: the outflow of tank i is a_i sqrt(2 g h_i).
    let q1 = a1 * (2.0 * g0 * h1).sqrt();
    let q2 = a2 * (2.0 * g0 * h2).sqrt();
    let q3 = a3 * (2.0 * g0 * h3).sqrt();
    let q4 = a4 * (2.0 * g0 * h4).sqrt();

    der h1 = (q3 - q1 + gamma1 * k1 * v1) / A1;
    der h2 = (q4 - q2 + gamma2 * k2 * v2) / A2;
    der h3 = ((1.0 - gamma2) * k2 * v2 - q3) / A3;
    der h4 = ((1.0 - gamma1) * k1 * v1 - q4) / A4;

    /// Level of tank 1
    output h1: "cm" = h1;
    /// Level of tank 2
    output h2: "cm" = h2;

    /// The vector field x' = F(x, u).
    fn dynamics = vector_field();
    /// Jacobian of the vector field over the states, then the inputs.
    fn dynamics_jacobian = jacobian(vector_field, [x, u]);
    /// Input-output linearization of the lower levels: y' = f(x) + G(x) u.
    fn f_g = io_linearization([h1, h2], [1, 1]);

    // A trim holds the lower levels: the upper levels and both voltages balance all four tanks.
    control trim_unknowns = [h3, h4, v1, v2];
    control trim_balance = [h1, h2, h3, h4];
    // A run stops when a tank runs dry (below 0.1 mm) or overflows (the tanks are 20 cm tall); the envelope
    // above, where the derivatives are verified, keeps clear of the root's infinite slope at 0.
    control limits = [h1 = 0.01..20.0, h2 = 0.01..20.0, h3 = 0.01..20.0, h4 = 0.01..20.0];
    // Steps of +1 cm; the tanks' time constants are about a minute.
    control step = [h1 = 1.0, h2 = 1.0];
    control bandwidth = 0.05;
    // A campaign's default: +-10 % on the outlets, +-5 % on the pumps and the valves.
    control spread = [a1 = 0.1, a2 = 0.1, a3 = 0.1, a4 = 0.1, k1 = 0.05, k2 = 0.05, gamma1 = 0.05, gamma2 = 0.05];
}
