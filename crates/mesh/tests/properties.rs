//! Property tests of the readers and writers:
//!
//! - no reader panics, hangs or over-allocates on random bytes, nor on random
//!   mutations (byte flips, truncations, insertions) of valid files of every
//!   format;
//! - write → read is lossless: bit-exact positions where the format stores
//!   `f64` (OFF, OBJ, PLY), within `f32` rounding elsewhere (STL, glTF, GLB).

#![allow(clippy::unwrap_used)] // Tests unwrap: a failure is the assertion.

use cqhb_mesh::io::{Encoding, read_bytes, write_bytes};
use cqhb_mesh::{Format, TriMesh, WriteOptions};
use proptest::prelude::*;

/// A random mesh: `n` vertices with arbitrary finite coordinates, triangles
/// over them, every vertex used (so STL, which stores triangle soup, can
/// give the same vertex set back).
fn arb_mesh() -> impl Strategy<Value = TriMesh> {
    (3usize..40).prop_flat_map(|n| {
        let coord = prop_oneof![
            -1e3f64..1e3,
            any::<f64>().prop_filter("finite", |x| x.is_finite() && x.abs() < 1e30),
        ];
        (
            prop::collection::vec([coord.clone(), coord.clone(), coord], n),
            prop::collection::vec([0..n as u32, 0..n as u32, 0..n as u32], 1..60),
        )
            .prop_map(move |(positions, mut tris)| {
                // Use every vertex at least once.
                for v in 0..n as u32 {
                    tris.push([v, (v + 1) % n as u32, (v + 2) % n as u32]);
                }
                TriMesh::new(positions, tris).unwrap()
            })
    })
}

fn samples() -> Vec<(Format, Encoding, Vec<u8>)> {
    let mesh = cqhb_mesh::synthetic::icosphere(1).unwrap();
    let colors = Some(vec![[0.2, 0.4, 0.6]; mesh.n_vertices()]);
    let mut out = Vec::new();
    for format in Format::ALL {
        for encoding in [
            Encoding::Ascii,
            Encoding::BinaryLittleEndian,
            Encoding::BinaryBigEndian,
        ] {
            if format == Format::Stl && encoding == Encoding::BinaryBigEndian {
                continue;
            }
            let vertex_colors = if format.supports_colors() {
                colors.clone()
            } else {
                None
            };
            let opts = WriteOptions {
                vertex_colors,
                encoding,
            };
            out.push((format, encoding, write_bytes(&mesh, format, &opts).unwrap()));
        }
    }
    out
}

#[derive(Debug, Clone)]
enum Mutation {
    Flip(usize, u8),
    Truncate(usize),
    Insert(usize, Vec<u8>),
    Delete(usize, usize),
}

fn arb_mutations() -> impl Strategy<Value = Vec<Mutation>> {
    let m = prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Mutation::Flip(i, b)),
        any::<usize>().prop_map(Mutation::Truncate),
        (any::<usize>(), prop::collection::vec(any::<u8>(), 1..8))
            .prop_map(|(i, b)| Mutation::Insert(i, b)),
        (any::<usize>(), 1usize..16).prop_map(|(i, k)| Mutation::Delete(i, k)),
        // Digits are the bytes that matter most in text formats and counts.
        (any::<usize>(), b'0'..=b'9').prop_map(|(i, b)| Mutation::Flip(i, b)),
    ];
    prop::collection::vec(m, 1..4)
}

fn apply(mut bytes: Vec<u8>, muts: &[Mutation]) -> Vec<u8> {
    for m in muts {
        let len = bytes.len().max(1);
        match m {
            Mutation::Flip(i, b) => {
                if !bytes.is_empty() {
                    let i = i % len;
                    bytes[i] = *b;
                }
            }
            Mutation::Truncate(i) => bytes.truncate(i % len),
            Mutation::Insert(i, b) => {
                let i = i % (bytes.len() + 1);
                bytes.splice(i..i, b.iter().copied());
            }
            Mutation::Delete(i, k) => {
                if !bytes.is_empty() {
                    let i = i % len;
                    let end = (i + k).min(bytes.len());
                    bytes.drain(i..end);
                }
            }
        }
    }
    bytes
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..512)) {
        for format in Format::ALL {
            let _ = read_bytes(&bytes, format);
        }
    }

    #[test]
    fn random_bytes_with_a_valid_magic_never_panic(
        magic in prop::sample::select(vec![&b"OFF\n"[..], b"ply\nformat ascii 1.0\n", b"ply\nformat binary_little_endian 1.0\n", b"solid x\n", b"glTF\x02\0\0\0", b"{\"asset\":{\"version\":\"2.0\"},", b"v 1 2 3\n"]),
        tail in prop::collection::vec(any::<u8>(), 0..256),
    ) {
        let mut bytes = magic.to_vec();
        bytes.extend(tail);
        for format in Format::ALL {
            let _ = read_bytes(&bytes, format);
        }
    }

    #[test]
    fn mutated_valid_files_never_panic(which in any::<prop::sample::Index>(), muts in arb_mutations()) {
        let samples = samples();
        let (format, _, bytes) = &samples[which.index(samples.len())];
        let bytes = apply(bytes.clone(), &muts);
        // Every reader, not just the file's own: users pass wrong extensions.
        let _ = read_bytes(&bytes, *format);
        for other in Format::ALL {
            let _ = read_bytes(&bytes, other);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn exact_formats_round_trip_bit_for_bit(mesh in arb_mesh()) {
        for (format, encodings) in [
            (Format::Off, &[Encoding::Ascii][..]),
            (Format::Obj, &[Encoding::Ascii][..]),
            (Format::Ply, &[Encoding::Ascii, Encoding::BinaryLittleEndian, Encoding::BinaryBigEndian][..]),
        ] {
            for &encoding in encodings {
                let opts = WriteOptions { vertex_colors: None, encoding };
                let back = read_bytes(&write_bytes(&mesh, format, &opts).unwrap(), format).unwrap();
                prop_assert_eq!(&back, &mesh, "{} {:?}", format, encoding);
            }
        }
    }

    #[test]
    fn f32_formats_round_trip_within_rounding(mesh in arb_mesh()) {
        for (format, encoding) in [
            (Format::Stl, Encoding::Ascii),
            (Format::Stl, Encoding::BinaryLittleEndian),
            (Format::Gltf, Encoding::default()),
            (Format::Glb, Encoding::default()),
        ] {
            let opts = WriteOptions { vertex_colors: None, encoding };
            let back = read_bytes(&write_bytes(&mesh, format, &opts).unwrap(), format).unwrap();
            prop_assert_eq!(back.n_triangles(), mesh.n_triangles());
            for t in 0..mesh.n_triangles() {
                for (p, q) in mesh.corners(t).iter().zip(back.corners(t).iter()) {
                    for k in 0..3 {
                        let tol = 1.2e-7 * p[k].abs() + f64::from(f32::MIN_POSITIVE);
                        prop_assert!((p[k] - q[k]).abs() <= tol, "{} {:?}: {:?} vs {:?}", format, encoding, p, q);
                    }
                }
            }
            if format != Format::Stl {
                prop_assert_eq!(back.triangles(), mesh.triangles());
            }
        }
    }
}
