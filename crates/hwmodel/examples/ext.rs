use hwmodel::vectors::*;
use hwmodel::*;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let cfg = config::load(std::path::Path::new(&a[1])).unwrap();
    let unit: Unit = a[2].parse().unwrap();
    let mut m = Model::new(&cfg, unit);
    for e in extremes(&m) {
        let (g, w) = evaluate(&mut m, &e.raws);
        let s = reference::shade(&cfg, unit, &e.raws);
        println!(
            "{:32} got {:?} ref {:?} diff {:.4} spec {:.4} n {:?}",
            e.label, g, w, s.diffuse, s.specular, s.normal
        );
    }
}
