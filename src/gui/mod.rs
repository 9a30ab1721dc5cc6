pub fn run() -> Result<(), eframe::Error> { Ok(()) }
