//! OpenVDB out (being written: see issue 15).
