//! glTF binary scenes out (being written: see issue 15).
