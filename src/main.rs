fn main() {
    eprintln!("thermoreg: not built yet");
    std::process::exit(2);
}
