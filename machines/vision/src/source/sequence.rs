//! Image sequences on disk.
//!
//! Layout (what `rig track --images DIR` reads):
//!
//! * **one camera**: the image files directly in `DIR`, taken in order of
//!   their file names (zero-pad the numbers: `img_0001.png`, ...);
//! * **several cameras**: `DIR/cam0`, `DIR/cam1`, ... (consecutive from 0),
//!   each laid out as for one camera and holding the same number of images;
//!   frame `k` is the `k`-th image of every camera.
//!
//! Files ending in `.pgm`, `.pnm`, `.ppm` or `.png` (any case) are images;
//! other files are ignored. Colour images are converted to gray. Frame `k`
//! has sequence number `k` and timestamp `k / frame_rate` (25 Hz unless set).

use super::{FrameSet, FrameSource, SourceError};
use std::path::{Path, PathBuf};

const EXTENSIONS: [&str; 4] = ["pgm", "pnm", "ppm", "png"];

/// Frames read from image files.
#[derive(Clone, Debug)]
pub struct ImageSequence {
    root: PathBuf,
    /// Per camera, the files in frame order.
    files: Vec<Vec<PathBuf>>,
    frame_rate: f64,
    next: usize,
}

fn is_image(p: &Path) -> bool {
    p.is_file()
        && p.extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| EXTENSIONS.iter().any(|x| e.eq_ignore_ascii_case(x)))
}

fn list_images(dir: &Path) -> Result<Vec<PathBuf>, SourceError> {
    let entries = std::fs::read_dir(dir).map_err(|source| SourceError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| is_image(p))
        .collect();
    files.sort();
    Ok(files)
}

impl ImageSequence {
    /// Open a directory laid out as in the module docs.
    pub fn open(dir: impl AsRef<Path>) -> Result<ImageSequence, SourceError> {
        let root = dir.as_ref().to_path_buf();
        let layout = |message: String| SourceError::Layout {
            path: root.clone(),
            message,
        };
        let mut camera_dirs = Vec::new();
        while root.join(format!("cam{}", camera_dirs.len())).is_dir() {
            camera_dirs.push(root.join(format!("cam{}", camera_dirs.len())));
        }
        let files = if camera_dirs.is_empty() {
            vec![list_images(&root)?]
        } else {
            camera_dirs
                .iter()
                .map(|d| list_images(d))
                .collect::<Result<Vec<_>, _>>()?
        };
        if files.iter().all(|f| f.is_empty()) {
            return Err(layout("no PGM or PNG images found".into()));
        }
        if let Some(k) = files.iter().position(|f| f.len() != files[0].len()) {
            return Err(layout(format!(
                "cam{k} has {} images but cam0 has {}",
                files[k].len(),
                files[0].len()
            )));
        }
        Ok(ImageSequence {
            root,
            files,
            frame_rate: 25.0,
            next: 0,
        })
    }

    /// Frames per second used for timestamps.
    pub fn with_frame_rate(mut self, hz: f64) -> ImageSequence {
        self.frame_rate = hz;
        self
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.files[0].len()
    }

    /// Whether there are no frames (never, once opened).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The directory read.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// The files of frame `k`, one per camera.
    pub fn frame_files(&self, k: usize) -> Option<Vec<&Path>> {
        self.files
            .iter()
            .map(|f| f.get(k).map(PathBuf::as_path))
            .collect()
    }

    /// Continue from frame `k`.
    pub fn seek(&mut self, k: usize) {
        self.next = k;
    }
}

/// Read one image file as 8-bit gray.
pub fn read_gray(path: &Path) -> Result<image::GrayImage, SourceError> {
    let img = image::ImageReader::open(path)
        .map_err(|source| SourceError::Io {
            path: path.to_path_buf(),
            source,
        })?
        .with_guessed_format()
        .map_err(|source| SourceError::Io {
            path: path.to_path_buf(),
            source,
        })?
        .decode()
        .map_err(|e| SourceError::Decode {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
    Ok(img.into_luma8())
}

impl FrameSource for ImageSequence {
    fn next_frame(&mut self) -> Result<Option<FrameSet>, SourceError> {
        let k = self.next;
        let Some(paths) = self.frame_files(k) else {
            return Ok(None);
        };
        let images = paths
            .into_iter()
            .map(read_gray)
            .collect::<Result<Vec<_>, _>>()?;
        self.next += 1;
        Ok(Some(FrameSet {
            seq: k as u64,
            timestamp: k as f64 / self.frame_rate,
            images,
        }))
    }

    fn camera_count(&self) -> usize {
        self.files.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::{GrayImage, Luma};

    fn temp_dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("vision-seq-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn write(path: &Path, level: u8) {
        GrayImage::from_pixel(8, 6, Luma([level]))
            .save(path)
            .unwrap();
    }

    #[test]
    fn one_camera_reads_files_sorted_by_name() {
        let d = temp_dir("one");
        write(&d.join("f_002.png"), 2);
        write(&d.join("f_000.pgm"), 0);
        write(&d.join("f_001.png"), 1);
        std::fs::write(d.join("notes.txt"), "not an image").unwrap();
        let mut s = ImageSequence::open(&d).unwrap().with_frame_rate(10.0);
        assert_eq!((s.len(), s.camera_count()), (3, 1));
        for k in 0..3u8 {
            let f = s.next_frame().unwrap().unwrap();
            assert_eq!(f.seq, k as u64);
            assert!((f.timestamp - k as f64 / 10.0).abs() < 1e-12);
            assert_eq!(f.images[0].get_pixel(0, 0).0[0], k);
        }
        assert!(s.next_frame().unwrap().is_none());
    }

    #[test]
    fn several_cameras_come_from_cam_directories() {
        let d = temp_dir("three");
        for c in 0..3u8 {
            std::fs::create_dir_all(d.join(format!("cam{c}"))).unwrap();
            for k in 0..2u8 {
                write(&d.join(format!("cam{c}/{k:04}.png")), 10 * c + k);
            }
        }
        let mut s = ImageSequence::open(&d).unwrap();
        assert_eq!(s.camera_count(), 3);
        s.next_frame().unwrap();
        let f = s.next_frame().unwrap().unwrap();
        let levels: Vec<u8> = f.images.iter().map(|i| i.get_pixel(0, 0).0[0]).collect();
        assert_eq!(levels, vec![1, 11, 21]);
    }

    #[test]
    fn layout_errors_are_clear() {
        let d = temp_dir("bad");
        let e = ImageSequence::open(&d).unwrap_err().to_string();
        assert!(e.contains("no PGM or PNG images"), "{e}");
        std::fs::create_dir_all(d.join("cam0")).unwrap();
        std::fs::create_dir_all(d.join("cam1")).unwrap();
        write(&d.join("cam0/a.png"), 0);
        write(&d.join("cam0/b.png"), 0);
        write(&d.join("cam1/a.png"), 0);
        let e = ImageSequence::open(&d).unwrap_err().to_string();
        assert!(e.contains("cam1 has 1 images but cam0 has 2"), "{e}");
        let e = ImageSequence::open(d.join("missing")).unwrap_err();
        assert!(matches!(e, SourceError::Io { .. }));
    }

    #[test]
    fn a_corrupt_file_is_a_decode_error_naming_it() {
        let d = temp_dir("corrupt");
        std::fs::write(d.join("x.png"), b"not really a png").unwrap();
        let mut s = ImageSequence::open(&d).unwrap();
        let e = s.next_frame().unwrap_err().to_string();
        assert!(e.contains("x.png"), "{e}");
    }

    #[test]
    fn reads_the_castle_images() {
        let d = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../../shared/data/visp-castle-simu/Images");
        if !d.is_dir() {
            eprintln!("skipped: {} not found", d.display());
            return;
        }
        let mut s = ImageSequence::open(&d).unwrap();
        assert_eq!(s.len(), 40);
        let f = s.next_frame().unwrap().unwrap();
        assert_eq!(f.images[0].dimensions(), (640, 480));
    }
}
