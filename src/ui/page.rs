//! The viewer in a web page (issue #18): the same [`App`] as on the desktop, its settings in the
//! browser's `localStorage`, its window a canvas, its files handed over by the page
//! (`web/index.html`: the file input, drops, `?src=URL`) through [`super::platform`].

use super::app::App;
use super::platform::web::LocalStore;
use super::window::{ViewOptions, WindowError, start_in_page};

/// Starts the viewer on the default avatar and the demo, as `cargo run --release` does.
pub fn start() -> Result<(), WindowError> {
    // A panic's message to the console (the page would otherwise show only "unreachable").
    std::panic::set_hook(Box::new(|info| {
        web_sys::console::error_1(&format!("fbaview: {info}").into());
    }));
    let mut app = App::demo();
    if let Some(warning) = app.use_settings(Box::new(LocalStore)) {
        super::platform::log(&warning);
    }
    start_in_page(app, ViewOptions::default())
}
