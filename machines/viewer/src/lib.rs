//! Renderers fed by the view controller: a web viewer served on 127.0.0.1
//! and the thesis's Geomview.
