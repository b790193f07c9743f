//! The code generator: model -> `proc_macro2::TokenStream` (quote), the
//! expansion of `machine!`. (Being written.)
