use hwmodel::vectors::*;
use hwmodel::*;
fn main() {
    let cfg = config::load(std::path::Path::new("configs/default.toml")).unwrap();
    let mut m = Model::new(&cfg, Unit::Proposed);
    let vs = random_chunk(&m, 1, 0, CHUNK);
    let t = std::time::Instant::now();
    let mut acc = 0i128;
    for _ in 0..20 { for v in &vs { acc += m.eval(v)[0]; } }
    println!("eval {:?}/vec {acc}", t.elapsed() / (20 * CHUNK as u32));
    let t = std::time::Instant::now();
    for v in &vs { acc += reference::output_codes(&cfg, &reference::shade(&cfg, Unit::Proposed, v))[0]; }
    println!("ref {:?}/vec {acc}", t.elapsed() / (CHUNK as u32));
    let t = std::time::Instant::now();
    let _ = random_chunk(&m, 1, 1, CHUNK);
    println!("gen {:?}/vec", t.elapsed() / (CHUNK as u32));
}
