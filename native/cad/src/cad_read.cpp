#include "nurbs_atlas/cad.h"

#include <BRepAlgoAPI_Cut.hxx>
#include <BRepBuilderAPI_NurbsConvert.hxx>
#include <BRepFilletAPI_MakeFillet.hxx>
#include <BRepPrimAPI_MakeBox.hxx>
#include <BRepPrimAPI_MakeCylinder.hxx>
#include <gp_Ax2.hxx>
#include <TopoDS_Edge.hxx>
#include <BRepMesh_IncrementalMesh.hxx>
#include <BRepTools.hxx>
#include <BRepTools_WireExplorer.hxx>
#include <BRep_Builder.hxx>
#include <BRep_Tool.hxx>
#include <Bnd_Box.hxx>
#include <BRepBndLib.hxx>
#include <Geom2dConvert.hxx>
#include <Geom2d_BSplineCurve.hxx>
#include <Geom2d_TrimmedCurve.hxx>
#include <GeomConvert.hxx>
#include <Geom_BSplineSurface.hxx>
#include <Geom_BezierSurface.hxx>
#include <Geom_RectangularTrimmedSurface.hxx>
#include <IGESControl_Reader.hxx>
#include <Interface_Static.hxx>
#include <Message.hxx>
#include <Message_Messenger.hxx>
#include <Poly_Triangulation.hxx>
#include <STEPControl_Reader.hxx>
#include <Standard_Failure.hxx>
#include <TColStd_Array1OfReal.hxx>
#include <TColStd_Array2OfReal.hxx>
#include <TColgp_Array1OfPnt2d.hxx>
#include <TColgp_Array2OfPnt.hxx>
#include <TopExp.hxx>
#include <TopExp_Explorer.hxx>
#include <TopLoc_Location.hxx>
#include <TopTools_IndexedMapOfShape.hxx>
#include <TopoDS.hxx>
#include <TopoDS_Face.hxx>
#include <TopoDS_Vertex.hxx>
#include <TopoDS_Shape.hxx>
#include <TopoDS_Wire.hxx>

#include <algorithm>
#include <cmath>
#include <filesystem>

namespace nurbs_atlas {

namespace {

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

[[noreturn]] void fail(const std::string& path, const std::string& expected, const std::string& found) {
    throw InvalidInput({Problem{-1, {}, path, expected, found}});
}

NurbsSurface toSurface(const Handle(Geom_BSplineSurface) & bs) {
    NurbsSurface s;
    s.orderU = bs->UDegree() + 1;
    s.orderV = bs->VDegree() + 1;
    s.countU = bs->NbUPoles();
    s.countV = bs->NbVPoles();
    TColStd_Array1OfReal ku(1, s.countU + s.orderU), kv(1, s.countV + s.orderV);
    bs->UKnotSequence(ku);
    bs->VKnotSequence(kv);
    for (int i = ku.Lower(); i <= ku.Upper(); ++i) s.knotsU.push_back(ku(i));
    for (int i = kv.Lower(); i <= kv.Upper(); ++i) s.knotsV.push_back(kv(i));
    const bool rational = bs->IsURational() || bs->IsVRational();
    for (int j = 1; j <= s.countV; ++j)
        for (int i = 1; i <= s.countU; ++i) {
            const gp_Pnt p = bs->Pole(i, j);
            s.points.emplace_back(p.X(), p.Y(), p.Z());
            if (rational) s.weights.push_back(bs->Weight(i, j));
        }
    return s;
}

NurbsCurve2 toCurve(const Handle(Geom2d_BSplineCurve) & bc) {
    NurbsCurve2 c;
    c.order = bc->Degree() + 1;
    TColStd_Array1OfReal k(1, bc->NbPoles() + c.order);
    bc->KnotSequence(k);
    for (int i = k.Lower(); i <= k.Upper(); ++i) c.knots.push_back(k(i));
    for (int i = 1; i <= bc->NbPoles(); ++i) {
        const gp_Pnt2d p = bc->Pole(i);
        c.points.emplace_back(p.X(), p.Y());
        if (bc->IsRational()) c.weights.push_back(bc->Weight(i));
    }
    return c;
}

/// The face's surface as a non-periodic B-spline, or null with a reason.
Handle(Geom_BSplineSurface) faceSurface(const TopoDS_Face& face, std::string& why) {
    TopLoc_Location loc;
    Handle(Geom_Surface) g = BRep_Tool::Surface(face, loc);
    if (g.IsNull()) {
        why = "no surface";
        return nullptr;
    }
    if (auto t = Handle(Geom_RectangularTrimmedSurface)::DownCast(g)) g = t->BasisSurface();
    Handle(Geom_BSplineSurface) bs = Handle(Geom_BSplineSurface)::DownCast(g);
    if (bs.IsNull()) {
        try {
            bs = GeomConvert::SurfaceToBSplineSurface(g);  // Bezier and anything the converter left
        } catch (const Standard_Failure& e) {
            why = std::string("cannot convert the surface to a B-spline: ") + e.GetMessageString();
            return nullptr;
        }
    }
    if (bs.IsNull()) {
        why = "cannot convert the surface to a B-spline";
        return nullptr;
    }
    bs = Handle(Geom_BSplineSurface)::DownCast(bs->Copy());
    if (!loc.IsIdentity()) bs->Transform(loc.Transformation());
    if (bs->IsUPeriodic()) bs->SetUNotPeriodic();
    if (bs->IsVPeriodic()) bs->SetVNotPeriodic();
    return bs;
}

/// Puts the trims of a face on a closed surface together: each curve of a loop is
/// moved by whole periods to start where the previous one ended (pcurves on either
/// side of a seam), the loop into the domain; then gaps within the file's tolerance
/// (1e-3 of the domain) are closed by moving end control points — clamped B-splines
/// end at their end control points, so this closes them exactly — and control points
/// up to 2 % outside the domain are pulled onto it.
void tidyTrims(Patch& patch, bool closedU, bool closedV, double u0, double u1, double v0, double v1) {
    const double pu = u1 - u0, pv = v1 - v0, tol = 1e-3 * std::hypot(pu, pv);
    // Pcurves reach past the surface's domain by up to about 1 % in real files.
    const double overshoot = 2e-2 * std::hypot(pu, pv);
    auto shiftCurve = [](NurbsCurve2& c, const Eigen::Vector2d& d) {
        for (auto& p : c.points) p += d;
    };
    auto periods = [&](const Eigen::Vector2d& d) {
        return Eigen::Vector2d(closedU ? std::round(d.x() / pu) * pu : 0.0, closedV ? std::round(d.y() / pv) * pv : 0.0);
    };
    auto reverseCurve = [](NurbsCurve2& c) {
        const double a = c.knots.front(), b = c.knots.back();
        std::reverse(c.points.begin(), c.points.end());
        std::reverse(c.weights.begin(), c.weights.end());
        std::reverse(c.knots.begin(), c.knots.end());
        for (double& k : c.knots) k = a + b - k;
    };
    for (auto& loop : patch.trims) {
        auto chain = [&]() {
            for (std::size_t k = 1; k < loop.curves.size(); ++k) {
                const Eigen::Vector2d gap = loop.curves[k - 1].points.back() - loop.curves[k].points.front();
                const Eigen::Vector2d d = periods(gap);
                if (d.norm() > 0.0) shiftCurve(loop.curves[k], d);
            }
        };
        chain();
        // A loop that closes only a whole number of periods away has a curve running the
        // wrong way round the surface (one circle of a cylinder band): turn the curve
        // that spans half that jump, and chain again.
        if (!loop.curves.empty()) {
            const Eigen::Vector2d jump = loop.curves.back().points.back() - loop.curves.front().points.front();
            if (jump.norm() > tol && (jump - periods(jump)).norm() <= tol)
                for (auto& c : loop.curves)
                    if ((c.points.back() - c.points.front() - 0.5 * jump).norm() <= tol) {
                        reverseCurve(c);
                        chain();
                        break;
                    }
        }
        Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e300), hi = -lo;
        for (const auto& c : loop.curves)
            for (const auto& p : c.points) {
                lo = lo.cwiseMin(p);
                hi = hi.cwiseMax(p);
            }
        const Eigen::Vector2d centre = 0.5 * (lo + hi);
        Eigen::Vector2d d(closedU ? -std::floor((centre.x() - u0) / pu) * pu : 0.0,
                          closedV ? -std::floor((centre.y() - v0) / pv) * pv : 0.0);
        if (d.norm() > 0.0)
            for (auto& c : loop.curves) shiftCurve(c, d);
        // Close small gaps (the next curve's start wins) and pull slight overshoots in.
        for (std::size_t k = 0; k < loop.curves.size(); ++k) {
            NurbsCurve2& c = loop.curves[k];
            const NurbsCurve2& next = loop.curves[(k + 1) % loop.curves.size()];
            if ((c.points.back() - next.points.front()).norm() <= tol) c.points.back() = next.points.front();
        }
        for (auto& c : loop.curves)
            for (auto& p : c.points) {
                if (p.x() < u0 && p.x() > u0 - overshoot) p.x() = u0;
                if (p.x() > u1 && p.x() < u1 + overshoot) p.x() = u1;
                if (p.y() < v0 && p.y() > v0 - overshoot) p.y() = v0;
                if (p.y() > v1 && p.y() < v1 + overshoot) p.y() = v1;
            }
    }
}

}  // namespace

bool isCadFile(const std::string& path) {
    const std::string e = lower(std::filesystem::path(path).extension().string());
    return e == ".step" || e == ".stp" || e == ".iges" || e == ".igs" || e == ".brep";
}

CadImport readCad(const std::string& path) {
    CadImport out;
    if (!std::filesystem::exists(path)) fail(path, "an existing CAD file", "no such file");
    const std::string e = lower(std::filesystem::path(path).extension().string());
    // Open CASCADE's own progress output would go to stdout: silence it.
    for (auto& printer : Message::DefaultMessenger()->ChangePrinters()) printer->SetTraceLevel(Message_Fail);
    TopoDS_Shape shape;
    double metresPerUnit = 0.001;  // the readers convert to millimetres
    try {
        if (e == ".step" || e == ".stp") {
            out.format = "STEP";
            STEPControl_Reader reader;
            if (reader.ReadFile(path.c_str()) != IFSelect_RetDone) fail(path, "a STEP file Open CASCADE can read", "a read error");
            reader.TransferRoots();
            shape = reader.OneShape();
        } else if (e == ".iges" || e == ".igs") {
            out.format = "IGES";
            IGESControl_Reader reader;
            if (reader.ReadFile(path.c_str()) != IFSelect_RetDone) fail(path, "an IGES file Open CASCADE can read", "a read error");
            reader.TransferRoots();
            shape = reader.OneShape();
        } else if (e == ".brep") {
            out.format = "BRep";
            BRep_Builder builder;
            if (!BRepTools::Read(shape, path.c_str(), builder)) fail(path, "a BRep file Open CASCADE can read", "a read error");
            metresPerUnit = 0.001;  // BRep has no unit; taken as millimetres like the others
        } else {
            fail(path, "a .step, .stp, .iges, .igs or .brep file", "extension '" + e + "'");
        }
    } catch (const Standard_Failure& f) {
        fail(path, "a CAD file Open CASCADE can read", std::string("Open CASCADE failed: ") + f.GetMessageString());
    }
    if (shape.IsNull()) fail(path, "a shape with faces", "nothing transferred (e.g. a tessellated-only file)");
    // Every face as NURBS (analytic faces converted; pcurves become B-splines too).
    TopoDS_Shape nurbs = shape;
    try {
        BRepBuilderAPI_NurbsConvert conv(shape, Standard_True);
        if (conv.IsDone()) nurbs = conv.Shape();
    } catch (const Standard_Failure&) {
        // keep the original shape: faces are converted one by one below
    }
    TopTools_IndexedMapOfShape faces;
    TopExp::MapShapes(nurbs, TopAbs_FACE, faces);
    out.faces = faces.Extent();
    if (out.faces == 0) fail(path, "a shape with faces", "no face");
    out.model.metresPerUnit = metresPerUnit;
    for (int fi = 1; fi <= faces.Extent(); ++fi) {
        const TopoDS_Face face = TopoDS::Face(faces(fi));
        std::string why;
        try {
            Handle(Geom_BSplineSurface) bs = faceSurface(face, why);
            if (bs.IsNull()) {
                out.skipped.push_back({fi, why});
                continue;
            }
            Patch patch;
            patch.surface = toSurface(bs);
            // Closed as Open CASCADE says, or as the converted surface evaluates (to 1e-6).
            const bool closedU = bs->IsUClosed() || closedDirection(patch.surface, true, 1e-6);
            const bool closedV = bs->IsVClosed() || closedDirection(patch.surface, false, 1e-6);
            patch.name = "face " + std::to_string(fi);
            patch.sourceId = fi;
            patch.reversed = face.Orientation() == TopAbs_REVERSED;
            double u0, u1, v0, v1;
            bs->Bounds(u0, u1, v0, v1);
            const TopoDS_Wire outer = BRepTools::OuterWire(face);
            for (TopExp_Explorer w(face, TopAbs_WIRE); w.More(); w.Next()) {
                const TopoDS_Wire wire = TopoDS::Wire(w.Current());
                TrimLoop loop;
                loop.outer = wire.IsSame(outer);
                for (BRepTools_WireExplorer ex(wire, face); ex.More(); ex.Next()) {
                    const TopoDS_Edge& edge = ex.Current();
                    double a, b;
                    Handle(Geom2d_Curve) pc = BRep_Tool::CurveOnSurface(edge, face, a, b);
                    if (pc.IsNull()) continue;
                    if (BRep_Tool::Degenerated(edge) && std::abs(b - a) < 1e-12) continue;
                    if (!pc->IsPeriodic()) {  // parameters a hair outside the curve's range occur
                        a = std::max(a, pc->FirstParameter());
                        b = std::min(b, pc->LastParameter());
                    }
                    if (!(b > a)) continue;
                    Handle(Geom2d_BSplineCurve) bc =
                        Geom2dConvert::CurveToBSplineCurve(new Geom2d_TrimmedCurve(pc, a, b));
                    if (ex.Orientation() == TopAbs_REVERSED) bc->Reverse();
                    loop.curves.push_back(toCurve(bc));
                }
                if (!loop.curves.empty()) patch.trims.push_back(std::move(loop));
            }
            // Pcurves of a closed face may lie a period away from the (now open) domain.
            if (!patch.trims.empty()) {
                tidyTrims(patch, closedU, closedV, u0, u1, v0, v1);
                Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e300), hi = -lo;
                for (const auto& l : patch.trims)
                    for (const auto& c : l.curves)
                        for (const auto& p : c.points) {
                            lo = lo.cwiseMin(p);
                            hi = hi.cwiseMax(p);
                        }
                // A face whose trim is its whole domain is untrimmed.
                const double du = 1e-7 * (u1 - u0), dv = 1e-7 * (v1 - v0);
                if (patch.trims.size() == 1 && std::abs(lo.x() - u0) < du && std::abs(hi.x() - u1) < du &&
                    std::abs(lo.y() - v0) < dv && std::abs(hi.y() - v1) < dv && patch.trims[0].curves.size() <= 4)
                    patch.trims.clear();
            }
            const auto problems = validatePatch(patch, static_cast<int>(out.model.patches.size()));
            if (!problems.empty()) {
                out.skipped.push_back({fi, problems.front().message()});
                continue;
            }
            if (patch.isTrimmed()) ++out.trimmedFaces;
            out.model.patches.push_back(std::move(patch));
        } catch (const Standard_Failure& f) {
            out.skipped.push_back({fi, std::string("Open CASCADE failed: ") + f.GetMessageString()});
        }
    }
    out.shape = std::shared_ptr<void>(new TopoDS_Shape(nurbs), [](void* p) { delete static_cast<TopoDS_Shape*>(p); });
    return out;
}

void writeCadDemoPart(const std::string& path) {
    try {
        TopoDS_Shape block = BRepPrimAPI_MakeBox(60.0, 40.0, 20.0).Shape();
        BRepFilletAPI_MakeFillet fillet(block);
        for (TopExp_Explorer ex(block, TopAbs_EDGE); ex.More(); ex.Next()) {
            const TopoDS_Edge& e = TopoDS::Edge(ex.Current());
            TopoDS_Vertex a, b;
            TopExp::Vertices(e, a, b);
            const gp_Pnt pa = BRep_Tool::Pnt(a), pb = BRep_Tool::Pnt(b);
            if (std::abs(pa.X() - pb.X()) < 1e-9 && std::abs(pa.Y() - pb.Y()) < 1e-9) fillet.Add(6.0, e);  // vertical
        }
        TopoDS_Shape rounded = fillet.Shape();
        TopoDS_Shape hole = BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(30.0, 20.0, -1.0), gp_Dir(0, 0, 1)), 8.0, 22.0).Shape();
        TopoDS_Shape part = BRepAlgoAPI_Cut(rounded, hole).Shape();
        if (!BRepTools::Write(part, path.c_str())) fail(path, "a writable .brep path", "a write error");
    } catch (const Standard_Failure& f) {
        fail(path, "the embedded part built", std::string("Open CASCADE failed: ") + f.GetMessageString());
    }
}

Tessellation tessellateCad(const CadImport& cad, double relativeDeflection) {
    Tessellation t;
    if (!cad.shape) return t;
    const TopoDS_Shape& shape = *static_cast<const TopoDS_Shape*>(cad.shape.get());
    Bnd_Box box;
    BRepBndLib::Add(shape, box);
    const double diag = box.IsVoid() ? 1.0 : std::sqrt(box.SquareExtent());
    BRepMesh_IncrementalMesh mesher(shape, relativeDeflection * diag, Standard_False, 0.5, Standard_True);
    TopTools_IndexedMapOfShape faces;
    TopExp::MapShapes(shape, TopAbs_FACE, faces);
    std::vector<int> patchOfFace(faces.Extent() + 1, -1);
    for (std::size_t p = 0; p < cad.model.patches.size(); ++p) patchOfFace[cad.model.patches[p].sourceId] = static_cast<int>(p);
    for (int fi = 1; fi <= faces.Extent(); ++fi) {
        const int patch = patchOfFace[fi];
        if (patch < 0) continue;
        const TopoDS_Face face = TopoDS::Face(faces(fi));
        TopLoc_Location loc;
        Handle(Poly_Triangulation) tri = BRep_Tool::Triangulation(face, loc);
        if (tri.IsNull() || !tri->HasUVNodes()) continue;
        const int base = static_cast<int>(t.positions.size());
        const NurbsSurface& s = cad.model.patches[patch].surface;
        for (int i = 1; i <= tri->NbNodes(); ++i) {
            const gp_Pnt2d uv = tri->UVNode(i);
            t.parameters.emplace_back(uv.X(), uv.Y());
            t.positions.push_back(s.evaluatePoint(uv.X(), uv.Y()));  // the patch itself at the node's (u,v)
            t.vertexPatch.push_back(patch);
        }
        // Ours are counter-clockwise in (u,v) (along S_u × S_v): orient each by its (u,v) area.
        for (int k = 1; k <= tri->NbTriangles(); ++k) {
            int a, b, c;
            tri->Triangle(k).Get(a, b, c);
            const Eigen::Vector2d pa = t.parameters[base + a - 1], pb = t.parameters[base + b - 1],
                                  pc = t.parameters[base + c - 1];
            const Eigen::Vector2d e1 = pb - pa, e2 = pc - pa;
            if (e1.x() * e2.y() - e1.y() * e2.x() < 0.0) std::swap(b, c);
            t.triangles.push_back({base + a - 1, base + b - 1, base + c - 1});
            t.trianglePatch.push_back(patch);
        }
    }
    return t;
}

}  // namespace nurbs_atlas
