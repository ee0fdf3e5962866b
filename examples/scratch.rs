use ricochet::track::{background::Background, blobs::*, Image};
fn main() {
    let p = std::path::Path::new(&std::env::args().nth(1).unwrap()).to_path_buf();
    let mut r = ricochet::video::VideoReader::open(&p).unwrap();
    let (w, h) = (r.info().width, r.info().height);
    let mut frames = vec![];
    while let Some(f) = r.next_frame().unwrap() { frames.push(f.bgr.to_vec()); }
    let refs: Vec<&[u8]> = frames.iter().take(15).map(|f| f.as_slice()).collect();
    let bg = Background::median(&refs, w, h).unwrap();
    let step = (w / 640).max(1);
    for k in 3..12usize {
        let img = Image::new(&frames[k], w, h).unwrap();
        for b in foreground_blobs(&img, &bg, step, 25).iter().filter(|b| b.count > 3) {
            let inside = b.rect.x0 > step+1 && b.rect.y0 > step+1 && b.rect.x1 + step+1 < w && b.rect.y1 + step+1 < h;
            if !inside { continue; }
            let rect = b.rect.grow(step + 2, w, h);
            let m = moments(rect, |x, y| if fg_diff(&img, &bg, x, y) > 25 { 1.0 } else { 0.0 }).unwrap();
            let mut mx = 0u8; let mut sum = 0.0; let mut n = 0.0;
            for y in rect.y0..rect.y1 { for x in rect.x0..rect.x1 { let d = fg_diff(&img, &bg, x, y); mx = mx.max(d); if d > 25 { sum += d as f64; n += 1.0; } } }
            println!("frame {k}: ({:.0},{:.0}) d={:.1} streak={:.1} like={:.2} maxdiff {} meandiff {:.0} fill {:.2}", m.cx, m.cy, m.diameter, m.streak, m.mask_likeness(), mx, sum/n, m.area / (rect.width()*rect.height()) as f64);
        }
    }
}
