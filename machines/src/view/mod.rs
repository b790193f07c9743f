//! The virtual view controller supervisor. (Being built.)
