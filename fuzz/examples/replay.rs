//! Replays inputs through a target's checks without libFuzzer and says what each gave:
//! `cargo run --example replay -- fap path...` (or `bap`, `epf`, `fba`). A broken invariant panics.

fn main() {
    let mut args = std::env::args().skip(1);
    let target = args.next().expect("usage: replay fap|bap|epf|fba FILE...");
    for path in args {
        let data = std::fs::read(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
        let result = match target.as_str() {
            "fap" => fbaview_fuzz::check_fap(&data).map(|l| (l.warnings.len(), frames(&l.value))),
            "bap" => fbaview_fuzz::check_bap(&data).map(|l| (l.warnings.len(), frames(&l.value))),
            "epf" => {
                fbaview_fuzz::check_epf(&data).map(|l| (l.warnings.len(), l.value.planes.len()))
            }
            "fba" => match fbaview_fuzz::check_fba(&data) {
                None => {
                    println!("{path}: decoded without error, checks passed");
                    continue;
                }
                Some(e) => {
                    println!("{path}: bitstream error (after the checks passed): {e}");
                    continue;
                }
            },
            _ => panic!("unknown target `{target}` (fap, bap, epf or fba)"),
        };
        match result {
            Ok((w, n)) => println!("{path}: ok, {n} frames/planes, {w} warnings"),
            Err(e) => println!("{path}: error: {e}"),
        }
    }
}

fn frames(a: &fbaview::anim::Animation) -> usize {
    a.face.as_ref().map_or(0, |t| t.len()) + a.body.as_ref().map_or(0, |t| t.len())
}
