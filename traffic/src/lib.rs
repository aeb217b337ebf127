//! Placeholder until the libsumo binding lands.
