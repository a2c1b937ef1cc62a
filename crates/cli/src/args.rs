//! Low-level arguments: a one-to-one image of the flags. Validation happens
//! in each command's module.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};
use cqhb_mesh::Format;

/// Coupled quasi-harmonic bases for triangle meshes.
#[derive(Debug, Parser)]
#[command(name = "cqhb", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Counts, area, bounding box, components, boundary loops, genus and
    /// validation findings of one or more meshes.
    Info(InfoArgs),
    /// Converts a mesh between OFF, OBJ, PLY, STL, glTF and GLB.
    Convert(ConvertArgs),
    /// Writes a synthetic shape (icosphere, grid, torus, ellipsoid, bumpy sphere).
    Generate(GenerateArgs),
    /// Assembles the cotangent stiffness W and the mass D of a mesh: writes
    /// W.mtx, D.mtx (Matrix Market) and laplacian.json.
    Laplacian(LaplacianArgs),
    /// The k smallest eigenpairs of W φ = λ D φ (shift-invert block Lanczos):
    /// writes evals.npy, evecs.npy (n × k, float64, C order) and eigs.json.
    Eigs(EigsArgs),
    /// Coupled quasi-harmonic bases of two or more meshes from a few
    /// corresponding points: writes coupled_I.npy, coeffs_I.npy and couple.json.
    Couple(CoupleArgs),
    /// The main job on a built-in example: couples two synthetic
    /// non-isometric shapes with known correspondence and reports how much
    /// better their bases agree.
    Demo(DemoArgs),
    /// Point-to-point correspondence MESH_2 → MESH_1 from a few
    /// corresponding points, by a functional map in coupled bases (the
    /// paper's) or in Laplacian eigenbases: writes p2p_21.txt, fmap_12.npy
    /// and match.json.
    Match(MatchArgs),
    /// Mean geodesic error (normalized by √area of MESH_1) and cumulative
    /// curve of a point-to-point map against ground truth.
    Eval(EvalArgs),
    /// Pose transfer (eq. 7): the low frequencies of SOURCE's embedding
    /// with TARGET's details, in coupled bases.
    PoseTransfer(PoseArgs),
    /// Simultaneous spectral editing (eq. 21): anchors displaced on MESH_0,
    /// the same spectral edit applied to the coupled MESH_1.
    Edit(EditArgs),
    /// Dissimilarity matrix of a collection from joint diagonalization of
    /// every pair (Fig. 9), with nearest-neighbour class accuracy.
    Similarity(SimilarityArgs),
    /// Renders a mesh (optionally coloured by a per-vertex field) to PNG,
    /// headless: hot (red) positive, cold (blue) negative.
    Render(RenderArgs),
}

/// Parses a mesh format name (`off`, `obj`, `ply`, `stl`, `gltf`, `glb`), for overriding a file extension.
fn parse_format(name: &str) -> Result<Format, String> {
    Format::from_name(name).ok_or_else(|| {
        let names: Vec<_> = Format::ALL.iter().map(|f| f.extension()).collect();
        format!(
            "unknown mesh format {name:?} (one of: {})",
            names.join(", ")
        )
    })
}

#[derive(Debug, Args)]
pub struct InfoArgs {
    /// Mesh files (format from the extension unless --format is given).
    #[arg(required = true)]
    pub meshes: Vec<PathBuf>,
    /// Print JSON: one object for one mesh, a list for several.
    #[arg(long)]
    pub json: bool,
    /// Read every input as this format.
    #[arg(long, value_parser = parse_format)]
    pub format: Option<Format>,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum ColormapArg {
    /// Sequential (perceptually uniform), for non-negative fields.
    Viridis,
    /// Diverging blue–white–red, symmetric around zero: for basis functions.
    Coolwarm,
}

#[derive(Debug, Args)]
pub struct ConvertArgs {
    /// Input mesh.
    pub input: PathBuf,
    /// Output mesh (written atomically).
    pub output: PathBuf,
    /// Input format, overriding the extension.
    #[arg(long, value_parser = parse_format)]
    pub from: Option<Format>,
    /// Output format, overriding the extension.
    #[arg(long, value_parser = parse_format)]
    pub to: Option<Format>,
    /// Write PLY or STL as text instead of binary.
    #[arg(long, conflicts_with = "big_endian")]
    pub ascii: bool,
    /// Write binary PLY big endian.
    #[arg(long)]
    pub big_endian: bool,
    /// Colour the vertices by a scalar field: a text file with one number per
    /// vertex (one a line). Look at it in any glTF viewer with a .glb output.
    #[arg(long, value_name = "FILE")]
    pub scalar: Option<PathBuf>,
    /// Colormap for --scalar.
    #[arg(long, value_enum, default_value = "coolwarm", requires = "scalar")]
    pub colormap: ColormapArg,
}

#[derive(Debug, Args)]
pub struct GenerateArgs {
    #[command(subcommand)]
    pub shape: ShapeArg,
    /// Midpoint-subdivide the shape this many times (each one ×4 triangles).
    #[arg(long, default_value_t = 0, global = true)]
    pub subdivide: u32,
    /// Add seeded Gaussian noise of this standard deviation to every coordinate.
    #[arg(long, default_value_t = 0.0, global = true)]
    pub jitter: f64,
    /// Seed of the jitter.
    #[arg(long, default_value_t = 0, global = true)]
    pub seed: u64,
}

#[derive(Debug, Subcommand)]
pub enum ShapeArg {
    /// Unit icosphere: icosahedron subdivided LEVEL times, vertices on the unit sphere.
    Icosphere {
        /// Subdivision level (level 5: 10,242 vertices; 6: 40,962).
        #[arg(long, default_value_t = 3)]
        level: u32,
        /// Output mesh.
        out: PathBuf,
    },
    /// Flat WIDTH × HEIGHT rectangle in the z = 0 plane (has a boundary).
    Grid {
        /// Cells along x.
        #[arg(long, default_value_t = 32)]
        nx: usize,
        /// Cells along y.
        #[arg(long, default_value_t = 32)]
        ny: usize,
        /// Extent along x.
        #[arg(long, default_value_t = 1.0)]
        width: f64,
        /// Extent along y.
        #[arg(long, default_value_t = 1.0)]
        height: f64,
        /// Output mesh.
        out: PathBuf,
    },
    /// Torus around the z axis.
    Torus {
        /// Segments around the z axis.
        #[arg(long, default_value_t = 64)]
        major_segments: usize,
        /// Segments around the tube.
        #[arg(long, default_value_t = 24)]
        minor_segments: usize,
        /// Distance from the axis to the tube's centre.
        #[arg(long, default_value_t = 1.0)]
        major_radius: f64,
        /// Radius of the tube.
        #[arg(long, default_value_t = 0.3)]
        minor_radius: f64,
        /// Output mesh.
        out: PathBuf,
    },
    /// Icosphere scaled by semi-axes A, B, C (same connectivity as the icosphere).
    Ellipsoid {
        /// Subdivision level.
        #[arg(long, default_value_t = 3)]
        level: u32,
        /// Semi-axes, comma separated.
        #[arg(long, value_delimiter = ',', default_values_t = [1.0, 0.8, 0.6])]
        axes: Vec<f64>,
        /// Output mesh.
        out: PathBuf,
    },
    /// Smooth radial deformation of the icosphere (same connectivity).
    Bumpy {
        /// Subdivision level.
        #[arg(long, default_value_t = 3)]
        level: u32,
        /// Number of Gaussian bumps.
        #[arg(long, default_value_t = 6)]
        bumps: usize,
        /// Height of each bump (added to the unit radius; negative for dents).
        #[arg(long, default_value_t = 0.3, allow_negative_numbers = true)]
        amplitude: f64,
        /// Width of each bump (chordal distance on the unit sphere).
        #[arg(long, default_value_t = 0.4)]
        width: f64,
        /// Seed of the bump directions.
        #[arg(long = "bump-seed", default_value_t = 0)]
        bump_seed: u64,
        /// Output mesh.
        out: PathBuf,
    },
}

impl ShapeArg {
    /// The output mesh.
    pub fn out(&self) -> &std::path::Path {
        match self {
            Self::Icosphere { out, .. }
            | Self::Grid { out, .. }
            | Self::Torus { out, .. }
            | Self::Ellipsoid { out, .. }
            | Self::Bumpy { out, .. } => out,
        }
    }
}

#[derive(Debug, Args)]
pub struct LaplacianArgs {
    /// Input mesh.
    pub mesh: PathBuf,
    /// Output folder (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Mass matrix: barycentric (lumped, the paper's), voronoi (mixed
    /// Voronoi, Meyer et al. 2003) or full (consistent FEM).
    #[arg(long, default_value = "barycentric")]
    pub mass: cqhb_laplacian::MassKind,
    /// Flip to the intrinsic Delaunay triangulation first (all off-diagonal
    /// weights of W then non-positive).
    #[arg(long)]
    pub intrinsic_delaunay: bool,
    /// Refuse degenerate and near-degenerate triangles (an error naming the
    /// face) instead of mollifying them.
    #[arg(long)]
    pub strict: bool,
    /// Read the input as this format, overriding the extension.
    #[arg(long, value_parser = parse_format)]
    pub format: Option<Format>,
}

#[derive(Debug, Args)]
pub struct EigsArgs {
    /// Input mesh.
    pub mesh: PathBuf,
    /// Number of eigenpairs.
    #[arg(long)]
    pub k: usize,
    /// Mass matrix: barycentric, voronoi or full.
    #[arg(long, default_value = "barycentric")]
    pub mass: cqhb_laplacian::MassKind,
    /// Shift σ (the k eigenvalues nearest σ come back). Default: slightly
    /// below 0, scaled to the mesh (−1e-4 × mean of diag(W)/diag(D)).
    #[arg(long, allow_negative_numbers = true)]
    pub sigma: Option<f64>,
    /// Output folder (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Use the intrinsic Delaunay Laplacian.
    #[arg(long)]
    pub intrinsic_delaunay: bool,
    /// No progress bar on stderr.
    #[arg(long)]
    pub quiet: bool,
    /// Read the input as this format, overriding the extension.
    #[arg(long, value_parser = parse_format)]
    pub format: Option<Format>,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum PenaltyArg {
    /// Eq. 11: off-diagonal terms plus the diagonal pulled to the
    /// eigenvalues (the coupled basis stays ordered by frequency).
    Ordered,
    /// Eq. 9: off-diagonal terms only.
    Off,
}

/// Parameters of the coupled bases shared by `couple` and `demo`.
#[derive(Debug, Args)]
pub struct CoupleOptions {
    /// Number k of coupled basis functions per mesh.
    #[arg(long, default_value_t = 20)]
    pub k: usize,
    /// Number k' of Laplace–Beltrami eigenfunctions they are combined from (k' ≥ k).
    #[arg(long, default_value_t = 40)]
    pub k_prime: usize,
    /// Coupling weight μ (dimensionless: eigenvalues are divided by λ_k' and
    /// the coupling rows normalized; see cqhb-joint's docs).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub mu: f64,
    /// Off-diagonality penalty.
    #[arg(long, value_enum, default_value = "ordered")]
    pub penalty: PenaltyArg,
    /// Optimizer iteration budget.
    #[arg(long, default_value_t = 2000)]
    pub max_iterations: usize,
    /// Mass matrix: barycentric (the paper's), voronoi or full.
    #[arg(long, default_value = "barycentric")]
    pub mass: cqhb_laplacian::MassKind,
    /// No progress bars on stderr.
    #[arg(long)]
    pub quiet: bool,
}

#[derive(Debug, Args)]
pub struct CoupleArgs {
    /// Input meshes (two or more), numbered 0, 1, … in this order.
    #[arg(required = true, num_args = 2..)]
    pub meshes: Vec<PathBuf>,
    /// Correspondences. With two meshes: FILE, lines `i j` (vertex i of mesh
    /// 0 ↔ vertex j of mesh 1). With more: I:J:FILE once per coupled pair.
    /// FILE may be `identity` for meshes sharing one connectivity (vertex i ↔
    /// vertex i; use with --sample), or `A.vts,B.vts`: two line-aligned
    /// index lists (TOSCA's; add --corr-one-based).
    #[arg(long, required_unless_present = "functions")]
    pub corr: Vec<String>,
    /// Indices in the --corr files start at 1 (default 0).
    #[arg(long)]
    pub corr_one_based: bool,
    /// Keep only this many correspondences per pair, spread by farthest-point
    /// sampling on the first mesh of the pair.
    #[arg(long)]
    pub sample: Option<usize>,
    /// Coupling by corresponding functions: A.npy,B.npy (two meshes) or
    /// I:J:A.npy,B.npy, once per coupled pair. A is an n_I × q float64
    /// matrix (C order, one function per column, one row per vertex of mesh
    /// I), B the n_J × q matrix of the corresponding functions on mesh J,
    /// column-aligned with A; a vector is one function.
    #[arg(long, value_name = "SPEC")]
    pub functions: Vec<String>,
    /// Frequency weights V of eq. 10 on every coupling: a text file of k
    /// numbers, one per line (v_1 … v_k, finite, non-negative, typically
    /// decreasing; blank lines and `#` comments skipped). Default V = I.
    #[arg(long, value_name = "FILE")]
    pub weights: Option<PathBuf>,
    /// The μ → ∞ limit in closed form (orthogonal Procrustes, eqs. 12–13):
    /// minimizes the coupling residual alone, ignoring --mu and --penalty.
    #[arg(long, conflicts_with = "band")]
    pub procrustes: bool,
    /// Band-wise coupling (paper §3): the first k eigenfunctions split into
    /// k/SIZE bands of SIZE consecutive ones, one small problem each. SIZE
    /// must divide --k; the paper asks for SIZE above the number of points.
    #[arg(long, value_name = "SIZE")]
    pub band: Option<usize>,
    #[command(flatten)]
    pub options: CoupleOptions,
    /// Output folder (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Read every input as this format, overriding the extension.
    #[arg(long, value_parser = parse_format)]
    pub format: Option<Format>,
}

#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Output folder (created if missing).
    #[arg(long, default_value = "cqhb-demo")]
    pub out: PathBuf,
    /// Icosphere level of the two shapes (4: 2,562 vertices each).
    #[arg(long, default_value_t = cqhb_apps::demo::DEFAULT_LEVEL)]
    pub level: u32,
    /// Number of correspondences given to the coupling (farthest-point
    /// samples of shape 0, mapped by the ground truth).
    #[arg(long, default_value_t = 20)]
    pub points: usize,
    #[command(flatten)]
    pub options: CoupleOptions,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum MethodArg {
    /// The default: wave-kernel functional map (eq. 18 with descriptor
    /// commutativity), then ZoomOut anchored at the correspondences by their
    /// geodesic distances, wave kernel signatures and distance orientations,
    /// to --zoomout-k (docs/MATCHING.md).
    Anchored,
    /// The paper's eq. 19: diagonal map in bases coupled with the correspondences.
    #[value(alias = "eq19")]
    Coupled,
    /// Eq. 18: the standard functional map in Laplacian eigenbases, the
    /// correspondences turned into landmark descriptors.
    Laplacian,
    /// Beyond the paper: eq. 18 with descriptor commutativity in coupled bases.
    CoupledFull,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum RefineArg {
    /// Nearest neighbours in the spectral embedding.
    None,
    /// The ICP-like alternation of Ovsjanikov et al. 2012.
    Icp,
    /// ZoomOut (Melzi et al. 2019) up to --zoomout-k.
    Zoomout,
}

#[derive(Debug, Args)]
pub struct MatchArgs {
    /// The shape matched onto (vertices of MESH_2 get a vertex of MESH_1).
    pub mesh_1: PathBuf,
    /// The shape whose vertices are matched.
    pub mesh_2: PathBuf,
    /// Correspondences `i j` (vertex i of MESH_1 ↔ vertex j of MESH_2), or
    /// `A.vts,B.vts`, or `identity`; not with --auto.
    #[arg(long, required_unless_present = "auto", conflicts_with = "auto")]
    pub corr: Option<String>,
    /// No correspondences: match from intrinsic descriptors alone (wave
    /// kernel signatures with orientation operators), then refine with the
    /// anchored method from landmarks the map picks (docs/MATCHING.md).
    #[arg(long)]
    pub auto: bool,
    /// Indices in the --corr files start at 1 (default 0).
    #[arg(long)]
    pub corr_one_based: bool,
    /// Use only this many correspondences (farthest-point samples on
    /// MESH_1); with --auto, write this many well-spread correspondences of
    /// the map found (farthest-point samples on MESH_2) to corr.txt, for
    /// `cqhb couple --corr`.
    #[arg(long)]
    pub sample: Option<usize>,
    /// Functional-map method.
    #[arg(long, value_enum, default_value = "anchored")]
    pub method: MethodArg,
    /// Refinement of the point map.
    #[arg(long, value_enum, default_value = "none")]
    pub refine: RefineArg,
    /// Size of the final map of the anchored method (default 100) and of
    /// ZoomOut (default 60); eigenpairs computed accordingly.
    #[arg(long)]
    pub zoomout_k: Option<usize>,
    /// Weight of descriptor commutativity in eq. 18 (Laplacian method; pyFM's
    /// w_dcomm), 0 for off.
    #[arg(long, default_value_t = 1.0)]
    pub descriptor_commutativity: f64,
    /// Weight of Laplacian commutativity in eq. 18 (Laplacian method; pyFM's w_lap).
    #[arg(long, default_value_t = 1e-3)]
    pub laplacian_commutativity: f64,
    /// Rounds of re-coupling from the map found (coupled method): the paper's
    /// loop rough correspondence → coupled bases → map → re-couple.
    #[arg(long, default_value_t = 0)]
    pub recouple: usize,
    /// Correspondences sampled from the map per re-coupling round.
    #[arg(long, default_value_t = 50)]
    pub recouple_points: usize,
    /// Ground truth to evaluate against (same syntax as --corr), optional.
    #[arg(long)]
    pub truth: Option<String>,
    /// Indices in the --truth files start at 1 (default 0).
    #[arg(long, requires = "truth")]
    pub truth_one_based: bool,
    #[command(flatten)]
    pub options: CoupleOptions,
    /// Output folder (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Read the inputs as this format, overriding the extension.
    #[arg(long, value_parser = parse_format)]
    pub format: Option<Format>,
}

#[derive(Debug, Args)]
pub struct EvalArgs {
    /// The shape the map lands on.
    pub mesh_1: PathBuf,
    /// The shape whose vertices are mapped.
    pub mesh_2: PathBuf,
    /// The map: line i holds the vertex of MESH_1 for vertex i of MESH_2
    /// (0-based, as `cqhb match` writes it).
    #[arg(long)]
    pub p2p: PathBuf,
    /// Indices in --p2p start at 1 (default 0).
    #[arg(long)]
    pub p2p_one_based: bool,
    /// Ground truth (`i j` pairs, `A.vts,B.vts` or `identity`).
    #[arg(long)]
    pub truth: String,
    /// Indices in the --truth files start at 1 (default 0).
    #[arg(long)]
    pub truth_one_based: bool,
    /// Write the report (mean, curve) to this JSON file as well.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Read the inputs as this format, overriding the extension.
    #[arg(long, value_parser = parse_format)]
    pub format: Option<Format>,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum BasisArg {
    /// Coupled bases (the paper's method).
    Coupled,
    /// Separate Laplacian eigenbases (the failure case of Fig. 3).
    Laplacian,
}

#[derive(Debug, Args)]
pub struct PoseArgs {
    /// The shape whose pose is taken.
    pub source: PathBuf,
    /// The shape whose details are kept.
    pub target: PathBuf,
    /// Correspondences `i j` (vertex i of SOURCE ↔ vertex j of TARGET), `A,B` index lists or `identity`.
    #[arg(long)]
    pub corr: String,
    /// Indices in the --corr files start at 1 (default 0).
    #[arg(long)]
    pub corr_one_based: bool,
    /// Use only this many correspondences (farthest-point samples on SOURCE).
    #[arg(long)]
    pub sample: Option<usize>,
    /// Number of transferred coefficients (the paper: 6).
    #[arg(long, default_value_t = 6)]
    pub count: usize,
    /// First transferred coefficient (0 also moves the target to the source's centroid).
    #[arg(long, default_value_t = 1)]
    pub first: usize,
    /// Bases the coefficients live in.
    #[arg(long, value_enum, default_value = "coupled")]
    pub basis: BasisArg,
    #[command(flatten)]
    pub options: CoupleOptions,
    /// Output mesh (TARGET's connectivity, new positions; any format).
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(Debug, Args)]
pub struct EditArgs {
    /// The edited shape.
    pub mesh_0: PathBuf,
    /// The shape the edit is transferred to.
    pub mesh_1: PathBuf,
    /// Correspondences `i j` (vertex i of MESH_0 ↔ vertex j of MESH_1), `A,B` index lists or `identity`.
    #[arg(long)]
    pub corr: String,
    /// Anchors on MESH_0: lines `vertex dx dy dz`.
    #[arg(long)]
    pub anchors: PathBuf,
    /// Indices in the --corr files start at 1 (default 0).
    #[arg(long)]
    pub corr_one_based: bool,
    /// Vertex indices in --anchors start at 1 (default 0).
    #[arg(long)]
    pub anchors_one_based: bool,
    /// Use only this many correspondences.
    #[arg(long)]
    pub sample: Option<usize>,
    /// Bending weight k_b.
    #[arg(long, default_value_t = 1.0)]
    pub bending: f64,
    /// Stretching weight k_c.
    #[arg(long, default_value_t = 1.0)]
    pub stretching: f64,
    #[command(flatten)]
    pub options: CoupleOptions,
    /// Output folder: edited_0.off, edited_1.off, edit.json.
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(Debug, Args)]
pub struct SimilarityArgs {
    /// The collection.
    #[arg(required_unless_present = "merge", num_args = 2..)]
    pub meshes: Vec<PathBuf>,
    /// One index list per mesh, line-aligned across meshes (TOSCA's .vts),
    /// in the order of the meshes. Without them every pair is coupled from
    /// correspondences of the automatic matcher's landmark-free map (`cqhb
    /// match --auto` before its refinement), matched both ways, the lower
    /// ratio kept.
    #[arg(long, num_args = 2..)]
    pub landmarks: Vec<PathBuf>,
    /// Indices in the --landmarks files start at 1 (TOSCA's .vts are; default 0).
    #[arg(long)]
    pub landmarks_one_based: bool,
    /// Correspondences per pair: farthest-point samples of the first mesh's
    /// landmarks, or (without --landmarks) of the second mesh of the pair
    /// with their automatic matches.
    #[arg(long, default_value_t = 25)]
    pub points: usize,
    /// Keep each mesh's eigenbasis in this folder (created if missing),
    /// keyed by a hash of the mesh file and every parameter of the basis,
    /// and reuse it in later runs and other shards.
    #[arg(long, value_name = "DIR")]
    pub cache: Option<PathBuf>,
    /// Compute only shard I of N (0-based: 0 ≤ I < N, as Slurm's
    /// SLURM_ARRAY_TASK_ID and Kubernetes' JOB_COMPLETION_INDEX count): the
    /// pairs numbered I mod N, into --out as shard.json and values.npy, for
    /// --merge.
    #[arg(long, value_name = "I/N", value_parser = parse_shard)]
    pub shard: Option<(usize, usize)>,
    /// Assemble the matrix from the folders of `--shard I/N` runs (all N of
    /// them, each once) instead of computing; no meshes are read.
    #[arg(
        long,
        value_name = "DIR",
        num_args = 1..,
        conflicts_with_all = ["meshes", "landmarks", "cache", "shard"]
    )]
    pub merge: Vec<PathBuf>,
    #[command(flatten)]
    pub options: CoupleOptions,
    /// Output folder: dissimilarity.npy, dissimilarity.csv, similarity.json
    /// (with --shard: shard.json, values.npy). A killed run restarted with
    /// the same --out and inputs resumes from the pairs it had finished.
    #[arg(long)]
    pub out: PathBuf,
}

/// `I/N` of `--shard`.
fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let (i, n) = s
        .split_once('/')
        .ok_or_else(|| format!("{s:?}: expected I/N, e.g. 0/4"))?;
    let i: usize = i
        .trim()
        .parse()
        .map_err(|_| format!("{s:?}: I is not a whole number"))?;
    let n: usize = n
        .trim()
        .parse()
        .map_err(|_| format!("{s:?}: N is not a whole number"))?;
    if n == 0 {
        return Err(format!("{s:?}: N must be at least 1"));
    }
    if i >= n {
        return Err(format!(
            "{s:?}: shards are numbered from 0, so I must be below N (0 to {})",
            n - 1
        ));
    }
    Ok((i, n))
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum ViewArg {
    /// Looking along +y, z up.
    Front,
    /// Looking along −y, z up.
    Back,
    /// Looking along +x, z up.
    Left,
    /// Looking along −x, z up.
    Right,
    /// Looking down −z, y up.
    Top,
    /// Looking along −z, y up (meshes modelled y-up, like most scanned data).
    FrontYUp,
}

#[derive(Debug, Args)]
pub struct RenderArgs {
    /// The mesh.
    pub mesh: PathBuf,
    /// Per-vertex field: a float64 `.npy` (a vector, or an n × k matrix with --column).
    #[arg(long)]
    pub field: Option<PathBuf>,
    /// Column of a matrix --field (e.g. the j-th basis function of coupled_0.npy).
    #[arg(long, default_value_t = 0)]
    pub column: usize,
    /// Views, one panel each (comma separated).
    #[arg(long, value_enum, value_delimiter = ',', default_value = "front-y-up")]
    pub view: Vec<ViewArg>,
    /// Panel width in pixels.
    #[arg(long, default_value_t = 800)]
    pub width: u32,
    /// Panel height in pixels.
    #[arg(long, default_value_t = 600)]
    pub height: u32,
    /// Output PNG (written atomically).
    #[arg(long)]
    pub out: PathBuf,
    /// Read the mesh as this format, overriding the extension.
    #[arg(long, value_parser = parse_format)]
    pub format: Option<Format>,
}
