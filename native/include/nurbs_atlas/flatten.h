#pragma once
/// \file flatten.h
/// Flattening one patch (paper §4): a spring network on a regular grid in the
/// patch's parameter domain, springs on grid edges and cell diagonals with rest
/// length = 3D distance, energy E = Σ (‖t_i − t_j‖ / ‖p_i − p_j‖ − 1)².

#include <cmath>
#include <vector>

#include "nurbs_atlas/model.h"
#include "nurbs_atlas/run_context.h"

namespace nurbs_atlas {

enum class Diagonals { None = 0, One = 1, Two = 2 };

/// The widest turn around a pole (radians) at which the flattening welds the pole's grid
/// row to one point; around a wider pole the row is left apart and opens into a short
/// edge. The CAD reader cuts open faces that run wider around a pole into pieces within it.
constexpr double kWeldPoleAngle = 2.0 * M_PI / 3.0;

enum class FlattenSolver {
    /// Default: Newton with Eigen's sparse LDLᵀ (one symbolic factorisation per patch,
    /// shared with the conformal start) and a backtracking line search; the true
    /// Hessian where it is positive definite, else the projected one and a step along
    /// negative curvature, whichever gains more.
    Newton,
    Paper,  ///< the published one: each vertex relaxed against its 1-ring in turn (nonlinear Gauss–Seidel)
};

struct FlattenOptions {
    int gridCells = 16;                    ///< cells per direction (paper: 16); 0 = automatic (see autoGridCells)
    Diagonals diagonals = Diagonals::Two;  ///< One is the paper's worse variant, kept for its table
    FlattenSolver solver = FlattenSolver::Newton;
    int maxIterations = 0;                 ///< Newton steps or Gauss–Seidel sweeps; 0 = solver default (100 / 20000)
    double tolerance = 1e-13;              ///< stop when the relative energy decrease of a step is below this
    double zeroLength = 1e-9;              ///< springs shorter than this × grid diagonal are dropped (poles, collapsed edges)
    /// No cell of the (fold-free) start may fold or turn non-convex: each corner
    /// triangle (a cell corner and its two neighbours) that starts positive stays so.
    /// Newton adds a barrier on each corner triangle's area, acting from half its 3D
    /// area down, which also keeps spots the texture NURBS cannot follow out of the
    /// flattening; the paper solver halves any vertex move that would flip one. On
    /// patches whose edge-length minimum folds (the teapot's spout, Blender's sphere)
    /// this trades spring energy for a usable texture. false: the paper's energy
    /// alone, and the paper solver exactly as published.
    bool preventFoldovers = true;
};

/// The grid used for a patch: `gridCells`, or with 0 the larger of 16 and the
/// number of control points along the direction + 4, so that the fit stays well
/// posed on patches with many control points. Capped at 128.
int autoGridCells(const NurbsSurface& s, int requested, bool alongU);

struct FlattenResult {
    int cellsU = 0, cellsV = 0;             ///< vertex (i, j) is index j * (cellsU + 1) + i
    std::vector<Eigen::Vector2d> params;    ///< (u,v) of each grid vertex
    std::vector<Eigen::Vector3d> points;    ///< S(u,v)
    std::vector<Eigen::Vector2d> flat;      ///< the flattened position t of each vertex (model units)
    std::vector<char> active;               ///< vertex belongs to a kept cell (inside or touching the trim)
    std::vector<char> activeCell;           ///< per cell (i, j) at j * cellsU + i
    /// Per vertex: the vertex whose flattened position it shares. A grid border that
    /// the surface collapses to one point (a pole, a collapsed edge) around which the
    /// patch turns by at most 120° is one point of the flattening too; a wider pole (a
    /// dome's full turn) is left apart, and every other vertex is its own.
    std::vector<int> weld;
    int springs = 0;                        ///< springs in the network
    int droppedSprings = 0;                 ///< of (near) zero rest length
    double startEnergy = 0.0;               ///< energy of the start parameterisation
    double energy = 0.0;                    ///< final spring energy (the paper's, without Newton's barrier)
    int iterations = 0;                     ///< Newton steps or Gauss–Seidel sweeps
    bool converged = false;
    int foldovers = 0;                      ///< active cells whose orientation flipped (target: 0)
    double orientation = 1.0;               ///< +1: t keeps the orientation of (u,v); -1: mirrored (reversed patch)
    double seconds = 0.0;                   ///< wall time of this patch
};

/// Flattens one patch. Trimmed patches: the grid spans the bounding box of the
/// outer trim loop in (u,v), and only cells that touch the kept region carry
/// springs, so samples far outside the trim cannot distort what is kept.
/// The result is oriented so that, seen from the patch's kept side
/// (S_u × S_v, or its opposite for a reversed patch), it is counter-clockwise.
/// Precondition: the patch validates.
FlattenResult flattenPatch(const Patch& patch, const FlattenOptions& options = {});
/// The same on a finer grid, Newton starting from `coarser` (a flattening of the same
/// patch on a grid of the same domain): each new vertex where the coarser flattening puts
/// it, bilinearly within its cell. Where a new kept vertex falls in no kept cell of the
/// coarser grid (or for the paper's solver), it starts as flattenPatch does.
FlattenResult flattenPatch(const Patch& patch, const FlattenOptions& options, const FlattenResult& coarser);

/// Every patch, in parallel on context.threads() workers; identical results for
/// any thread count. Validates the model first (InvalidInput).
std::vector<FlattenResult> flattenModel(const Model& model, const FlattenOptions& options = {},
                                        RunContext* context = nullptr);

/// The spring energy of a placement (for tests and solver comparisons).
double springEnergy(const FlattenResult& network, const std::vector<Eigen::Vector2d>& flat, Diagonals diagonals,
                    double zeroLength = 1e-9);

}  // namespace nurbs_atlas
