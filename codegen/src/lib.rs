//! dynsurf-codegen: the model language, symbolic core, derivations and emitters.
