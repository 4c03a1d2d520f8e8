#include "nurbs_atlas/cad.h"
#include "nurbs_atlas/flatten.h"
#include "nurbs_atlas/tessellate.h"

#include <array>
#include <map>

#include <BRepAlgoAPI_Cut.hxx>
#include <BRepBuilderAPI_Copy.hxx>
#include <BRepBuilderAPI_NurbsConvert.hxx>
#include <BRepAdaptor_Curve.hxx>
#include <BRepAdaptor_Surface.hxx>
#include <GeomProjLib.hxx>
#include <GeomAPI_ProjectPointOnCurve.hxx>
#include <BRepLib.hxx>
#include <Geom_Surface.hxx>
#include <Geom2d_Curve.hxx>
#include <TopTools_MapOfShape.hxx>
#include <TopoDS_Iterator.hxx>
#include <TopTools_DataMapOfShapeShape.hxx>
#include <BRepFilletAPI_MakeFillet.hxx>
#include <BRepPrimAPI_MakeBox.hxx>
#include <BRepPrimAPI_MakeCylinder.hxx>
#include <BRepPrimAPI_MakeCone.hxx>
#include <BRepPrimAPI_MakeSphere.hxx>
#include <BRepPrimAPI_MakeTorus.hxx>
#include <BRepBuilderAPI_Transform.hxx>
#include <gp_Trsf.hxx>
#include <gp_Ax3.hxx>
#include <Geom_ToroidalSurface.hxx>
#include <Geom_SphericalSurface.hxx>
#include <gp_Ax2.hxx>
#include <TopoDS_Edge.hxx>
#include <BRepMesh_IncrementalMesh.hxx>
#include <BRepTools.hxx>
#include <BRepTools_WireExplorer.hxx>
#include <BRep_Builder.hxx>
#include <BRep_Tool.hxx>
#include <Bnd_Box.hxx>
#include <Bnd_Box2d.hxx>
#include <BRepBndLib.hxx>
#include <Geom2dConvert.hxx>
#include <Geom2d_BSplineCurve.hxx>
#include <Geom2d_TrimmedCurve.hxx>
#include <Geom2d_Line.hxx>
#include <GeomConvert.hxx>
#include <Geom_BSplineSurface.hxx>
#include <Geom_BezierSurface.hxx>
#include <Geom_RectangularTrimmedSurface.hxx>
#include <IGESControl_Reader.hxx>
#include <IGESControl_Writer.hxx>
#include <STEPControl_Writer.hxx>
#include <Interface_Static.hxx>
#include <Message.hxx>
#include <Message_Messenger.hxx>
#include <Poly_Triangulation.hxx>
#include <STEPControl_Reader.hxx>
#include <Standard_Failure.hxx>
#include <TColStd_Array1OfReal.hxx>
#include <TColStd_Array1OfInteger.hxx>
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
#include <TopoDS_Compound.hxx>
#include <TopTools_IndexedDataMapOfShapeListOfShape.hxx>
#include <TopTools_ListOfShape.hxx>
#include <BRepPrimAPI_MakeRevol.hxx>
#include <BRepBuilderAPI_MakePolygon.hxx>
#include <BRepBuilderAPI_MakeFace.hxx>
#include <gp_Ax1.hxx>
#include <IGESCAFControl_Reader.hxx>
#include <STEPCAFControl_Reader.hxx>
#include <TDF_LabelSequence.hxx>
#include <TDataStd_Name.hxx>
#include <TDocStd_Document.hxx>
#include <XCAFApp_Application.hxx>
#include <XCAFDoc_DocumentTool.hxx>
#include <XCAFDoc_ShapeTool.hxx>
#include <XCAFPrs.hxx>
#include <XCAFPrs_IndexedDataMapOfShapeStyle.hxx>
#include <XCAFPrs_Style.hxx>
#include <Message_PrinterToReport.hxx>
#include <Message_Report.hxx>

#include <ShapeFix_Wireframe.hxx>
#include <ShapeUpgrade_FaceDivide.hxx>
#include <ShapeUpgrade_WireDivide.hxx>
#include <ShapeAnalysis_TransferParametersProj.hxx>
#include <ShapeUpgrade_ShapeDivide.hxx>
#include <ShapeUpgrade_SplitSurface.hxx>
#include <ShapeBuild_ReShape.hxx>
#include <ShapeExtend.hxx>
#include <TColStd_HSequenceOfReal.hxx>
#include <Precision.hxx>

#include <algorithm>
#include <optional>
#include <set>
#include <cmath>
#include <filesystem>
#include <functional>
#include <sstream>

namespace nurbs_atlas {

namespace {

/// What CadImport::shape holds: the converted shape and its faces in file order — with
/// closed faces cut, each face's pieces in its place — so that the mesher's faces map to
/// patches (face Patch::shapeFace, or face sourceId when the shape is the file's).
struct CadShape {
    TopoDS_Shape shape;
    std::vector<TopoDS_Face> faces;
};

/// A face's colour and name from the file's document (XCAF), when it has them.
struct FaceStyle {
    bool hasColour = false;
    Eigen::Vector3f colour{0.8f, 0.8f, 0.8f};
    std::string name;
};

std::string labelName(const TDF_Label& label) {
    Handle(TDataStd_Name) n;
    if (label.IsNull() || !label.FindAttribute(TDataStd_Name::GetID(), n)) return {};
    TCollection_AsciiString a(n->Get());
    return a.ToCString();
}

/// The shape of a document and every face's style: colours as Open CASCADE's
/// viewer would show them (a face's own colour over its solid's), names from the
/// face's label or else its solid's.
TopoDS_Shape documentShape(const Handle(TDocStd_Document) & doc, TopTools_IndexedMapOfShape& styledFaces,
                           std::vector<FaceStyle>& styles) {
    Handle(XCAFDoc_ShapeTool) tool = XCAFDoc_DocumentTool::ShapeTool(doc->Main());
    TDF_LabelSequence roots;
    tool->GetFreeShapes(roots);
    TopoDS_Shape shape;
    if (roots.Length() == 1) {
        shape = tool->GetShape(roots.Value(1));
    } else {
        TopoDS_Compound c;
        BRep_Builder b;
        b.MakeCompound(c);
        for (int i = 1; i <= roots.Length(); ++i) b.Add(c, tool->GetShape(roots.Value(i)));
        shape = c;
    }
    TopExp::MapShapes(shape, TopAbs_FACE, styledFaces);
    styles.assign(styledFaces.Extent() + 1, FaceStyle{});
    for (int i = 1; i <= roots.Length(); ++i) {
        XCAFPrs_IndexedDataMapOfShapeStyle settings;
        XCAFPrs::CollectStyleSettings(roots.Value(i), TopLoc_Location(), settings);
        // Solids and shells first, faces last: a face's own colour wins.
        for (int pass = 0; pass < 2; ++pass)
            for (int k = 1; k <= settings.Extent(); ++k) {
                const TopoDS_Shape& key = settings.FindKey(k);
                const XCAFPrs_Style& style = settings.FindFromIndex(k);
                if ((key.ShapeType() == TopAbs_FACE) != (pass == 1) || !style.IsSetColorSurf()) continue;
                const Quantity_Color& c = style.GetColorSurf();
                for (TopExp_Explorer f(key, TopAbs_FACE); f.More(); f.Next()) {
                    const int fi = styledFaces.FindIndex(f.Current());
                    if (fi <= 0) continue;
                    styles[fi].hasColour = true;
                    styles[fi].colour = Eigen::Vector3f(static_cast<float>(c.Red()), static_cast<float>(c.Green()),
                                                        static_cast<float>(c.Blue()));
                }
            }
    }
    // Names: the face's own label, else the solid's, else the root product's.
    for (TopExp_Explorer sol(shape, TopAbs_SOLID); sol.More(); sol.Next()) {
        TDF_Label sl;
        const std::string solidName = tool->Search(sol.Current(), sl, true, true, true) ? labelName(sl) : std::string();
        for (TopExp_Explorer f(sol.Current(), TopAbs_FACE); f.More(); f.Next()) {
            const int fi = styledFaces.FindIndex(f.Current());
            if (fi <= 0) continue;
            TDF_Label fl;
            std::string name = tool->Search(f.Current(), fl, false, false, true) ? labelName(fl) : std::string();
            styles[fi].name = name.empty() ? solidName : name;
        }
    }
    return shape;
}

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

[[noreturn]] void fail(const std::string& path, const std::string& expected, const std::string& found) {
    throw InvalidInput({Problem{-1, {}, path, expected, found}});
}

/// The diagonal of the shape's bounding box (1 for an empty one). Open CASCADE cannot bound
/// every face: its bounds of a B-spline pcurve throw (Standard_RangeError) on some faces of
/// valid files; such a face adds its vertices and its 3D edges instead.
double shapeSize(const TopoDS_Shape& shape) {
    Bnd_Box box;
    try {
        BRepBndLib::Add(shape, box);
    } catch (const Standard_Failure&) {
        box.SetVoid();
        for (TopExp_Explorer f(shape, TopAbs_FACE); f.More(); f.Next()) {
            Bnd_Box fb;
            try {
                BRepBndLib::Add(f.Current(), fb);
            } catch (const Standard_Failure&) {
                fb.SetVoid();
                for (TopExp_Explorer e(f.Current(), TopAbs_EDGE); e.More(); e.Next()) {
                    try {
                        BRepBndLib::Add(e.Current(), fb);
                    } catch (const Standard_Failure&) {
                        for (TopExp_Explorer v(e.Current(), TopAbs_VERTEX); v.More(); v.Next())
                            fb.Add(BRep_Tool::Pnt(TopoDS::Vertex(v.Current())));
                    }
                }
            }
            box.Add(fb);
        }
    }
    return box.IsVoid() ? 1.0 : std::sqrt(box.SquareExtent());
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

/// Whether the isocurve at w across `alongU` (v = w when alongU, u = w otherwise) is one
/// point over [a0, a1] to `tolerance`, at 9 points: an edge of the domain at a pole.
bool collapsedAt(const PointFunction& s, bool alongU, double w, double a0, double a1, double tolerance) {
    const Eigen::Vector3d p0 = alongU ? s(a0, w) : s(w, a0);
    for (int k = 1; k <= 8; ++k) {
        const double t = a0 + (a1 - a0) * k / 8.0;
        if (((alongU ? s(t, w) : s(w, t)) - p0).norm() > tolerance) return false;
    }
    return true;
}

PointFunction pointsOf(const NurbsSurface& s) {
    return [&s](double u, double v) { return s.evaluatePoint(u, v); };
}

/// Whether pcurve `pc` on [f, l] lies on the edge: the face's surface at the pcurve
/// meets the edge's 3D curve at 17 evenly spaced parameters, within `tol`.
bool pcurveFits(const Handle(Geom2d_Curve)& pc, double f, double l, const BRepAdaptor_Curve& c3,
                const BRepAdaptor_Surface& surf, double tol) {
    if (pc.IsNull()) return false;
    // A pcurve whose own range does not hold the edge's is cut short where it is read (its
    // values past the range are extrapolation): the knob written as STEP has a seam pcurve
    // converted onto a range that misses the edge's, which left its face's loop open.
    const double hair = 1e-9 * (1.0 + std::abs(f) + std::abs(l));
    if (!pc->IsPeriodic() && (pc->FirstParameter() > f + hair || pc->LastParameter() < l - hair)) return false;
    // The pcurve's poles span no more than the surface's domain, closed or not (2 % slack,
    // as tidyTrims allows; where it lies is left to tidyTrims, which moves pcurves a
    // period away back): near a cone's apex, where every u is one point in 3D, the
    // conversion's pcurves swing across the whole domain — a degree-9 one on a half cone
    // (NIST face 133) has poles from u = 0.09 to 6.2 and evaluates nearly inside, but not
    // quite — and on a periodic surface they may wind back and forth over several
    // periods while every sample lands on the edge (trj3's face 41).
    const double u0 = surf.FirstUParameter(), u1 = surf.LastUParameter(), v0 = surf.FirstVParameter(),
                 v1 = surf.LastVParameter();
    const double slack = 2e-2 * std::hypot(u1 - u0, v1 - v0);
    Bnd_Box2d span;
    if (auto bs = Handle(Geom2d_BSplineCurve)::DownCast(pc))
        for (int i = 1; i <= bs->NbPoles(); ++i) span.Add(bs->Pole(i));
    for (int k = 0; k <= 16; ++k) {
        const double t = f + (l - f) * k / 16.0;
        const gp_Pnt2d q = pc->Value(t);
        span.Add(q);
        if (surf.Value(q.X(), q.Y()).Distance(c3.Value(t)) > tol) return false;
    }
    double xa, ya, xb, yb;
    span.Get(xa, ya, xb, yb);
    return !(xb - xa > u1 - u0 + slack) && !(yb - ya > v1 - v0 + slack);
}

/// Whether pcurve `pc` on [a, b] lies on the 3D curve `c` (from c(f) to c(l)) in any
/// parametrisation: the surface at 17 points of the pcurve within `tol` of the curve, and
/// the pcurve's ends at the curve's ends.
bool liesOnEdge(const Handle(Geom2d_Curve)& pc, double a, double b, const Handle(Geom_Curve)& c, double f, double l,
                const BRepAdaptor_Surface& surf, double tol) {
    if (pc.IsNull() || c.IsNull() || !(b > a)) return false;
    auto at = [&](double t) {
        const gp_Pnt2d q = pc->Value(t);
        return surf.Value(q.X(), q.Y());
    };
    if (at(a).Distance(c->Value(f)) > tol || at(b).Distance(c->Value(l)) > tol) return false;
    for (int k = 1; k < 16; ++k) {
        GeomAPI_ProjectPointOnCurve onCurve(at(a + (b - a) * k / 16.0), c, f, l);
        if (onCurve.NbPoints() == 0 || onCurve.LowerDistance() > tol) return false;
    }
    return true;
}

/// Whether a seam's two pcurves (on [a1, b1] and [a2, b2]) lie at one place: their middles
/// within 1e-9 of `span`, the domain's diagonal.
bool atOnePlace(const Handle(Geom2d_Curve)& p1, double a1, double b1, const Handle(Geom2d_Curve)& p2, double a2,
                double b2, double span) {
    return p1->Value(0.5 * (a1 + b1)).Distance(p2->Value(0.5 * (a2 + b2))) <= 1e-9 * span;
}

/// Open CASCADE's NURBS conversion (7.6) breaks some pcurves: on faces of periodic
/// B-spline surfaces the second pcurve of a seam edge comes out as a line across the
/// domain (trj3's body: (0,0) → (1,0) for (0,1) → (0,0)), and on converted cones, spheres
/// and tori pcurves stop short of their vertex, so the wire no longer closes in (u,v).
/// Every pcurve of the face is checked against its edge in 3D; a broken one is rebuilt
/// — a seam's from its other pcurve, moved by the period, else by projecting the edge
/// onto the surface — in the shape itself, so the mesher sees the same trims as we do.
/// Returns the number of edges rebuilt.
int repairPcurves(const TopoDS_Face& orientedFace, const TopoDS_Face& original, const TopTools_DataMapOfShapeShape& originalEdge,
                  double modelSize) {
    int repaired = 0;
    // Read and written on the face taken forward: BRep_Tool picks a seam's pcurve by the
    // edge's orientation composed with the face's, BRep_Builder stores them by the edge's
    // alone.
    const TopoDS_Face face = TopoDS::Face(orientedFace.Oriented(TopAbs_FORWARD));
    BRepAdaptor_Surface surf(face, Standard_False);
    Handle(Geom_Surface) S = BRep_Tool::Surface(face);  // with the face's location applied
    if (S.IsNull()) return 0;
    double su0, su1, sv0, sv1;
    S->Bounds(su0, su1, sv0, sv1);
    const bool closedU = S->IsUClosed() || S->IsUPeriodic(), closedV = S->IsVClosed() || S->IsVPeriodic();
    BRep_Builder builder;
    TopTools_MapOfShape seen;
    for (TopExp_Explorer ex(face, TopAbs_EDGE); ex.More(); ex.Next()) {
        const TopoDS_Edge edge = TopoDS::Edge(ex.Current());
        if (!seen.Add(edge) || BRep_Tool::Degenerated(edge)) continue;
        double f3, l3;
        Handle(Geom_Curve) C = BRep_Tool::Curve(edge, f3, l3);  // located
        if (C.IsNull()) continue;
        const BRepAdaptor_Curve c3(edge);
        // The file's tolerance of the edge: the conversion raises an edge's tolerance to
        // whatever its broken pcurve misses by (trj3's face 41), which would pass it.
        const double fileTolerance = originalEdge.IsBound(edge) ? BRep_Tool::Tolerance(TopoDS::Edge(originalEdge.Find(edge)))
                                                                : BRep_Tool::Tolerance(edge);
        const double tol = std::max(10.0 * fileTolerance, 1e-6 * modelSize);
        // The file's own pcurve of the edge on the file's face (null where unknown).
        auto filePcurve = [&](double& a, double& b) -> Handle(Geom2d_Curve) {
            if (!originalEdge.IsBound(edge) || original.IsNull()) return nullptr;
            const TopoDS_Edge e0 = TopoDS::Edge(originalEdge.Find(edge).Oriented(edge.Orientation()));
            return BRep_Tool::CurveOnSurface(e0, TopoDS::Face(original.Oriented(TopAbs_FORWARD)), a, b);
        };
        // A new pcurve: the file's own, where it fits the converted surface too (a cone's
        // generator u = π is u = π on its rational B-spline), else the edge projected.
        auto project = [&]() -> Handle(Geom2d_Curve) {
            double a = 0.0, b = 0.0;
            const Handle(Geom2d_Curve) pc = filePcurve(a, b);
            if (!pc.IsNull() && std::abs(a - f3) < 1e-9 * (1.0 + std::abs(f3)) &&
                std::abs(b - l3) < 1e-9 * (1.0 + std::abs(l3)) && pcurveFits(pc, f3, l3, c3, surf, tol))
                return pc;
            try {
                return GeomProjLib::Curve2d(C, f3, l3, S);
            } catch (const Standard_Failure&) {
                return nullptr;
            }
        };
        if (BRep_Tool::IsClosed(edge, face)) {
            const TopoDS_Edge fwd = TopoDS::Edge(edge.Oriented(TopAbs_FORWARD));
            const TopoDS_Edge rev = TopoDS::Edge(edge.Oriented(TopAbs_REVERSED));
            double a1, b1, a2, b2;
            Handle(Geom2d_Curve) p1 = BRep_Tool::CurveOnSurface(fwd, face, a1, b1);
            Handle(Geom2d_Curve) p2 = BRep_Tool::CurveOnSurface(rev, face, a2, b2);
            const bool ok1 = pcurveFits(p1, a1, b1, c3, surf, tol);
            bool ok2 = pcurveFits(p2, a2, b2, c3, surf, tol);
            // Both on the same side of the seam (turbine's cone: both at u = 0) fit in 3D
            // but leave the wire open in (u,v): the second is rebuilt.
            if (ok1 && ok2 && atOnePlace(p1, a1, b1, p2, a2, b2, std::hypot(su1 - su0, sv1 - sv0))) ok2 = false;
            if (ok1 && ok2) continue;
            Handle(Geom2d_Curve) good = ok1 ? p1 : ok2 ? p2 : project();
            const double ga = ok1 ? a1 : ok2 ? a2 : f3, gb = ok1 ? b1 : ok2 ? b2 : l3;
            if (!pcurveFits(good, ga, gb, c3, surf, tol)) continue;
            // The other side of the seam: the good pcurve a period over, towards the domain.
            const gp_Pnt2d m = good->Value(0.5 * (ga + gb));
            gp_Vec2d shift(0.0, 0.0);
            if (closedU && std::abs(m.X() - su0) < 1e-6 * (su1 - su0) + 1e-12) shift.SetX(su1 - su0);
            else if (closedU && std::abs(m.X() - su1) < 1e-6 * (su1 - su0) + 1e-12) shift.SetX(su0 - su1);
            else if (closedV && std::abs(m.Y() - sv0) < 1e-6 * (sv1 - sv0) + 1e-12) shift.SetY(sv1 - sv0);
            else if (closedV && std::abs(m.Y() - sv1) < 1e-6 * (sv1 - sv0) + 1e-12) shift.SetY(sv0 - sv1);
            else continue;  // not on a domain edge: leave it to the trims' own checks
            Handle(Geom2d_Curve) other = Handle(Geom2d_Curve)::DownCast(good->Translated(shift));
            if (!pcurveFits(other, ga, gb, c3, surf, tol)) continue;
            // Which is whose: the forward pcurve is the one that was good, or the one
            // nearer the broken forward curve's start.
            Handle(Geom2d_Curve) forward = ok1 ? good : ok2 ? other : good, reversed = ok1 ? other : ok2 ? good : other;
            if (!ok1 && !ok2 && !p1.IsNull() && p1->Value(a1).Distance(other->Value(ga)) < p1->Value(a1).Distance(good->Value(ga)))
                std::swap(forward, reversed);
            builder.UpdateEdge(fwd, forward, reversed, face, BRep_Tool::Tolerance(edge));
            ++repaired;
        } else {
            double a, b;
            Handle(Geom2d_Curve) pc = BRep_Tool::CurveOnSurface(edge, face, a, b);
            const bool fits = pcurveFits(pc, a, b, c3, surf, tol);
            // The file's own pcurve, where it lies on the edge on the converted surface (in
            // any parametrisation).
            double a0 = 0.0, b0 = 0.0;
            Handle(Geom2d_Curve) own = filePcurve(a0, b0);
            if (!liesOnEdge(own, a0, b0, C, f3, l3, surf, tol)) own.Nullify();
            // A converted pcurve may fit in 3D and still run elsewhere in (u,v) than the
            // file's: along a pole, where every parameter is one point (trj3's face 41),
            // leaving a sliver of domain the face does not have. Ends compared up to whole
            // periods.
            auto runsElsewhere = [&]() {
                const double span = std::hypot(su1 - su0, sv1 - sv0);
                auto apart = [&](const gp_Pnt2d& p, const gp_Pnt2d& q) {
                    double du = p.X() - q.X(), dv = p.Y() - q.Y();
                    if (closedU) du -= std::round(du / (su1 - su0)) * (su1 - su0);
                    if (closedV) dv -= std::round(dv / (sv1 - sv0)) * (sv1 - sv0);
                    return std::hypot(du, dv) > 1e-6 * span;
                };
                return apart(pc->Value(a), own->Value(a0)) || apart(pc->Value(b), own->Value(b0));
            };
            if (fits && (own.IsNull() || !runsElsewhere())) continue;
            if (!fits) {
                Handle(Geom2d_Curve) proj = project();
                if (pcurveFits(proj, f3, l3, c3, surf, tol)) {
                    builder.UpdateEdge(edge, proj, face, BRep_Tool::Tolerance(edge));
                    builder.Range(edge, face, f3, l3);
                    ++repaired;
                    continue;
                }
            }
            // The file's pcurve may lie on the edge without running with its 3D curve at
            // equal parameters, whatever the file's tolerance says (trj3's face 41):
            // installed as it is, then made to run with the 3D curve by Open CASCADE's
            // SameParameter, which widens the edge's tolerance to what that reaches.
            if (own.IsNull()) continue;
            builder.UpdateEdge(edge, own, face, BRep_Tool::Tolerance(edge));
            builder.Range(edge, face, a0, b0);
            builder.SameParameter(edge, Standard_False);
            BRepLib::SameParameter(edge, tol);
            ++repaired;
        }
    }
    return repaired;
}

/// Whether a seam edge of the face has both its pcurves at one place (trj3's faces 39, 48,
/// 108 and 117 after the NURBS conversion: both at u = 0): the face reads, its trims chained
/// by whole periods, but its wire is open in (u,v), and Open CASCADE's face division then makes
/// pieces whose wires straddle the seam.
bool seamOnOneSide(const TopoDS_Face& orientedFace) {
    const TopoDS_Face face = TopoDS::Face(orientedFace.Oriented(TopAbs_FORWARD));
    Handle(Geom_Surface) S = BRep_Tool::Surface(face);
    if (S.IsNull()) return false;
    double su0, su1, sv0, sv1;
    S->Bounds(su0, su1, sv0, sv1);
    for (TopExp_Explorer ex(face, TopAbs_EDGE); ex.More(); ex.Next()) {
        const TopoDS_Edge edge = TopoDS::Edge(ex.Current());
        if (BRep_Tool::Degenerated(edge) || !BRep_Tool::IsClosed(edge, face)) continue;
        double a1, b1, a2, b2;
        Handle(Geom2d_Curve) p1 = BRep_Tool::CurveOnSurface(TopoDS::Edge(edge.Oriented(TopAbs_FORWARD)), face, a1, b1);
        Handle(Geom2d_Curve) p2 = BRep_Tool::CurveOnSurface(TopoDS::Edge(edge.Oriented(TopAbs_REVERSED)), face, a2, b2);
        if (!p1.IsNull() && !p2.IsNull() && atOnePlace(p1, a1, b1, p2, a2, b2, std::hypot(su1 - su0, sv1 - sv0)))
            return true;
    }
    return false;
}

/// Whether a pcurve of the face lies off its edge in 3D in any parametrisation (not only at
/// equal parameters, which edges split by the face division need not keep): trj3's face 6,
/// whose seam's second pcurve is a line across the domain on the domain's edge, reads as
/// untrimmed while its pieces are meshed along that line.
bool strayPcurve(const TopoDS_Face& orientedFace, double modelSize) {
    const TopoDS_Face face = TopoDS::Face(orientedFace.Oriented(TopAbs_FORWARD));
    BRepAdaptor_Surface surf(face, Standard_False);
    for (TopExp_Explorer ex(face, TopAbs_EDGE); ex.More(); ex.Next()) {
        const TopoDS_Edge edge = TopoDS::Edge(ex.Current());
        if (BRep_Tool::Degenerated(edge)) continue;
        double f3, l3;
        Handle(Geom_Curve) C = BRep_Tool::Curve(edge, f3, l3);
        if (C.IsNull()) continue;
        const double tol = std::max(10.0 * BRep_Tool::Tolerance(edge), 1e-6 * modelSize);
        double a, b;
        Handle(Geom2d_Curve) pc = BRep_Tool::CurveOnSurface(edge, face, a, b);
        // Running with the edge at equal parameters over the edge's own range, it lies on it:
        // the projections of any parametrisation are needed only where it does not.
        const bool sameRange = std::abs(a - f3) < 1e-9 * (1.0 + std::abs(f3)) && std::abs(b - l3) < 1e-9 * (1.0 + std::abs(l3));
        if (sameRange && pcurveFits(pc, a, b, BRepAdaptor_Curve(edge), surf, tol)) continue;
        if (!liesOnEdge(pc, a, b, C, f3, l3, surf, tol)) return true;
    }
    return false;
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

}  // namespace

namespace {

/// `c` as Open CASCADE's curve.
Handle(Geom2d_BSplineCurve) toOcc(const NurbsCurve2& c) {
    std::vector<double> knots;
    std::vector<int> mults;
    for (double k : c.knots) {
        if (!knots.empty() && k == knots.back()) ++mults.back();
        else {
            knots.push_back(k);
            mults.push_back(1);
        }
    }
    TColgp_Array1OfPnt2d poles(1, c.count());
    TColStd_Array1OfReal weights(1, c.count()), kn(1, static_cast<int>(knots.size()));
    TColStd_Array1OfInteger mu(1, static_cast<int>(knots.size()));
    for (int i = 0; i < c.count(); ++i) {
        poles(i + 1) = gp_Pnt2d(c.points[i].x(), c.points[i].y());
        weights(i + 1) = c.weights.empty() ? 1.0 : c.weights[i];
    }
    for (std::size_t i = 0; i < knots.size(); ++i) {
        kn(static_cast<int>(i) + 1) = knots[i];
        mu(static_cast<int>(i) + 1) = mults[i];
    }
    return c.weights.empty() ? new Geom2d_BSplineCurve(poles, kn, mu, c.order - 1)
                             : new Geom2d_BSplineCurve(poles, weights, kn, mu, c.order - 1);
}

/// `c` on [a, b] of its parameters.
NurbsCurve2 segmentOf(const NurbsCurve2& c, double a, double b) {
    Handle(Geom2d_BSplineCurve) bc = toOcc(c);
    bc->Segment(a, b);
    return toCurve(bc);
}

/// A curve sampled at 32 points per control point: parameters and points.
struct CurveSamples {
    std::vector<double> t;
    std::vector<Eigen::Vector2d> q;
    explicit CurveSamples(const NurbsCurve2& c) {
        const auto d = c.domain();
        const int n = 32 * std::max(1, c.count());
        for (int i = 0; i <= n; ++i) {
            t.push_back(d[0] + (d[1] - d[0]) * i / n);
            q.push_back(c.evaluatePoint(t.back()));
        }
    }
    int segments() const { return static_cast<int>(q.size()) - 1; }
};

/// Where the polylines `a` and `b` (a ending where b starts) cross, the crossing farthest
/// from that shared end along a: the segments' indices and the crossing's parameters.
/// Runs of 16 segments are compared segment by segment only where their boxes meet.
struct EarCrossing {
    int i = -1, j = -1;
    double atA = 0.0, atB = 0.0;
};
std::optional<EarCrossing> farthestCrossing(const CurveSamples& a, const CurveSamples& b) {
    constexpr int kRun = 16;
    auto boxes = [](const CurveSamples& c) {
        std::vector<Eigen::AlignedBox2d> out;
        for (int i = 0; i < c.segments(); i += kRun) {
            Eigen::AlignedBox2d box;
            for (int k = i; k <= std::min(c.segments(), i + kRun); ++k) box.extend(c.q[k]);
            out.push_back(box);
        }
        return out;
    };
    auto cross = [](const Eigen::Vector2d& u, const Eigen::Vector2d& v) { return u.x() * v.y() - u.y() * v.x(); };
    const std::vector<Eigen::AlignedBox2d> boxA = boxes(a), boxB = boxes(b);
    const int na = a.segments(), nb = b.segments();
    std::optional<EarCrossing> best;
    auto compare = [&](int i, int j) {
        if (i == na - 1 && j == 0) return;  // the shared end itself
        const Eigen::Vector2d d1 = a.q[i + 1] - a.q[i], d2 = b.q[j + 1] - b.q[j], w = b.q[j] - a.q[i];
        const double den = cross(d1, d2);
        if (den == 0.0) return;
        const double s = cross(w, d2) / den, r = cross(w, d1) / den;
        if (s <= 0.0 || s >= 1.0 || r <= 0.0 || r >= 1.0) return;
        if (!best || i < best->i)
            best = EarCrossing{i, j, a.t[i] + s * (a.t[i + 1] - a.t[i]), b.t[j] + r * (b.t[j + 1] - b.t[j])};
    };
    for (int ri = 0; ri < static_cast<int>(boxA.size()); ++ri)
        for (int rj = 0; rj < static_cast<int>(boxB.size()); ++rj)
            if (boxA[ri].intersects(boxB[rj]))
                for (int i = ri * kRun; i < std::min(na, (ri + 1) * kRun); ++i)
                    for (int j = rj * kRun; j < std::min(nb, (rj + 1) * kRun); ++j) compare(i, j);
    return best;
}

/// Two curves of a loop, `a` ending where `b` starts, that cross before that shared end
/// (two pcurves nearly tangent at their vertex: abc's faces 4 and 66) are cut at the
/// crossing, the ear dropped — where the ear is no wider in 3D than `width` and holds less
/// than half of either curve. The validation's own allowance for ears goes by their extent
/// in (u,v), not their width, so such a long thin ear is refused there. Returns whether it
/// cut.
bool cutEar(NurbsCurve2& a, NurbsCurve2& b, const NurbsSurface& surface, double width) {
    const CurveSamples sa(a), sb(b);
    const std::optional<EarCrossing> x = farthestCrossing(sa, sb);
    if (!x) return false;
    const auto da = a.domain(), db = b.domain();
    if (x->atA - da[0] < 0.5 * (da[1] - da[0]) || db[1] - x->atB < 0.5 * (db[1] - db[0])) return false;
    // The ear's width: every sample of each side within `width` of the other side in 3D.
    auto side = [&](const CurveSamples& c, int from, int to) {
        std::vector<Eigen::Vector3d> p;
        for (int i = from; i <= to; ++i) p.push_back(surface.evaluatePoint(c.q[i].x(), c.q[i].y()));
        return p;
    };
    const std::vector<Eigen::Vector3d> earA = side(sa, x->i, sa.segments()), earB = side(sb, 0, x->j + 1);
    auto within = [&](const std::vector<Eigen::Vector3d>& from, const std::vector<Eigen::Vector3d>& to) {
        for (const Eigen::Vector3d& p : from) {
            double nearest = INFINITY;
            for (std::size_t k = 0; k + 1 < to.size(); ++k) {
                const Eigen::Vector3d e = to[k + 1] - to[k];
                const double f = e.squaredNorm() > 0.0 ? std::clamp((p - to[k]).dot(e) / e.squaredNorm(), 0.0, 1.0) : 0.0;
                nearest = std::min(nearest, (to[k] + f * e - p).norm());
            }
            if (nearest > width) return false;
        }
        return true;
    };
    if (!within(earA, earB) || !within(earB, earA)) return false;
    a = segmentOf(a, da[0], x->atA);
    b = segmentOf(b, x->atB, db[1]);
    b.points.front() = a.points.back();
    return true;
}

/// A face's domain as tidyTrims sees it: its periods where it closes, and the edges the
/// surface collapses to a point (a sphere's poles).
struct TrimDomain {
    double u0, u1, v0, v1, pu, pv;
    bool closedU, closedV;
    bool poleU0 = false, poleU1 = false, poleV0 = false, poleV1 = false;

    /// d rounded to whole periods in each closed direction (0 in an open one).
    Eigen::Vector2d periods(const Eigen::Vector2d& d) const {
        return Eigen::Vector2d(closedU ? std::round(d.x() / pu) * pu : 0.0, closedV ? std::round(d.y() / pv) * pv : 0.0);
    }
    /// Whether a and b lie on one collapsed edge v = v0 or v1 (a period away counts where v
    /// closes): a gap between them runs along the pole, where every parameter is one point,
    /// so it is no reason to move a curve by periods.
    bool alongPoleU(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
        return (onPole(a.y(), v0, poleV0, pv, closedV) && onPole(b.y(), v0, poleV0, pv, closedV)) ||
               (onPole(a.y(), v1, poleV1, pv, closedV) && onPole(b.y(), v1, poleV1, pv, closedV));
    }
    /// The same on a collapsed edge u = u0 or u1.
    bool alongPoleV(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
        return (onPole(a.x(), u0, poleU0, pu, closedU) && onPole(b.x(), u0, poleU0, pu, closedU)) ||
               (onPole(a.x(), u1, poleU1, pu, closedU) && onPole(b.x(), u1, poleU1, pu, closedU));
    }
    /// Whether a curve lies on a collapsed edge of the domain (a pole edge of the B-rep).
    bool poleCurve(const NurbsCurve2& c) const {
        auto all = [&](auto on) { return std::all_of(c.points.begin(), c.points.end(), on); };
        return all([&](const Eigen::Vector2d& q) { return alongPoleU(q, c.points.front()); }) ||
               all([&](const Eigen::Vector2d& q) { return alongPoleV(q, c.points.front()); });
    }

private:
    static bool onPole(double x, double at, bool pole, double period, bool closed) {
        if (!pole) return false;
        const double d = x - at;
        return std::abs(closed ? d - std::round(d / period) * period : d) < 1e-9 * period;
    }
};

void shiftCurve(NurbsCurve2& c, const Eigen::Vector2d& d) {
    for (auto& p : c.points) p += d;
}

void reverseCurve(NurbsCurve2& c) {
    const double a = c.knots.front(), b = c.knots.back();
    std::reverse(c.points.begin(), c.points.end());
    std::reverse(c.weights.begin(), c.weights.end());
    std::reverse(c.knots.begin(), c.knots.end());
    for (double& k : c.knots) k = a + b - k;
}

/// Chains a loop's curves: each moved by whole periods to start where the previous one
/// ended (not along a pole), after turning round any pole edge the wire runs against the
/// loop (NIST's face 54, a sphere's lune, walked its pole backwards and crossed itself
/// along it); a loop that then closes only a whole number of periods away has a curve
/// running the wrong way round the surface (one circle of a cylinder band): the curve that
/// spans half that jump is turned, and the loop chained again.
void chainLoop(TrimLoop& loop, const TrimDomain& D, double tol) {
    for (std::size_t k = 1; k < loop.curves.size(); ++k) {
        NurbsCurve2& c = loop.curves[k];
        const Eigen::Vector2d a = loop.curves[k - 1].points.back();
        if (D.poleCurve(c) && (c.points.back() - a).norm() < (c.points.front() - a).norm()) reverseCurve(c);
    }
    auto chain = [&]() {
        for (std::size_t k = 1; k < loop.curves.size(); ++k) {
            const Eigen::Vector2d a = loop.curves[k - 1].points.back(), b = loop.curves[k].points.front();
            Eigen::Vector2d d = D.periods(a - b);
            if (D.alongPoleU(a, b)) d.x() = 0.0;
            if (D.alongPoleV(a, b)) d.y() = 0.0;
            if (d.norm() > 0.0) shiftCurve(loop.curves[k], d);
        }
    };
    chain();
    if (loop.curves.empty()) return;
    const Eigen::Vector2d jump = loop.curves.back().points.back() - loop.curves.front().points.front();
    if (jump.norm() > tol && (jump - D.periods(jump)).norm() <= tol)
        for (auto& c : loop.curves)
            if ((c.points.back() - c.points.front() - 0.5 * jump).norm() <= tol) {
                reverseCurve(c);
                chain();
                break;
            }
}

/// Moves the loop by whole periods so that the centre of its control points' box lies in
/// the domain.
void moveIntoDomain(TrimLoop& loop, const TrimDomain& D) {
    Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e300), hi = -lo;
    for (const auto& c : loop.curves)
        for (const auto& p : c.points) {
            lo = lo.cwiseMin(p);
            hi = hi.cwiseMax(p);
        }
    const Eigen::Vector2d centre = 0.5 * (lo + hi);
    Eigen::Vector2d d(D.closedU ? -std::floor((centre.x() - D.u0) / D.pu) * D.pu : 0.0,
                      D.closedV ? -std::floor((centre.y() - D.v0) / D.pv) * D.pv : 0.0);
    if (d.norm() > 0.0)
        for (auto& c : loop.curves) shiftCurve(c, d);
}

/// Closes small gaps between a loop's curves (the next curve's start wins), and ears where
/// neighbouring curves cross just before their vertex (cutEar). A gap wider than `tol` in
/// (u,v) is closed too where it is one point in 3D (within `tol3`): the B-rep's own tolerance
/// at the face's vertices (sloppy files put it there, and Open CASCADE accepts the face), or
/// 1e-5 of the patch's size (a surface compressed near a pole, whose pcurves disagree in
/// parameters only). Where the gap runs along an edge the surface collapses (a pole), the two
/// ends are joined by a line along it instead: moving the end there would bend the curve's
/// last span across the domain (the fuselage's nose: a quadratic from (1,1) bent to (0,0)
/// instead of (0,1)), and the mesher, which follows the file, would put nodes where the trim
/// says there is no surface.
void closeGaps(TrimLoop& loop, const NurbsSurface& surface, double tol, double tol3) {
    auto onePoint = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
        for (int k = 0; k <= 8; ++k) {  // the whole segment, not only its ends
            const Eigen::Vector2d m = a + (b - a) * (k / 8.0);
            if ((surface.evaluatePoint(m.x(), m.y()) - surface.evaluatePoint(a.x(), a.y())).norm() > tol3) return false;
        }
        return true;
    };
    std::vector<NurbsCurve2> joined;
    for (std::size_t k = 0; k < loop.curves.size(); ++k) {
        NurbsCurve2 c = loop.curves[k];
        const NurbsCurve2& next = loop.curves[(k + 1) % loop.curves.size()];
        const Eigen::Vector2d a = c.points.back(), b = next.points.front();
        const bool small = (a - b).norm() <= tol;
        const bool samePoint =
            !small && (surface.evaluatePoint(a.x(), a.y()) - surface.evaluatePoint(b.x(), b.y())).norm() <= tol3;
        const bool alongPole = samePoint && onePoint(a, b);
        if (small || (samePoint && !alongPole)) c.points.back() = b;
        joined.push_back(std::move(c));
        if (alongPole) {
            NurbsCurve2 line;
            line.order = 2;
            line.knots = {0.0, 0.0, 1.0, 1.0};
            line.points = {a, b};
            joined.push_back(std::move(line));
        }
    }
    loop.curves = std::move(joined);
    for (std::size_t k = 0; k < loop.curves.size() && loop.curves.size() > 2; ++k)
        cutEar(loop.curves[k], loop.curves[(k + 1) % loop.curves.size()], surface, tol3);
}

/// Pulls control points onto the domain: on an edge the surface collapses (a pole) however
/// far off, since every u there is one point (the curve stays on the pole); elsewhere up to
/// `overshoot` outside, and only on curves that leave the domain (a curve inside may well
/// have control points outside, a rational arc's middle one, and moving those would bend it).
void pullOntoDomain(TrimLoop& loop, const TrimDomain& D, double overshoot) {
    auto leaves = [&](const NurbsCurve2& c) {
        const auto dom = c.domain();
        const int samples = 8 * std::max(1, c.count());
        const double eu = 1e-12 * D.pu, ev = 1e-12 * D.pv;
        for (int i = 0; i <= samples; ++i) {
            const Eigen::Vector2d q = c.evaluatePoint(dom[0] + (dom[1] - dom[0]) * i / samples);
            if (q.x() < D.u0 - eu || q.x() > D.u1 + eu || q.y() < D.v0 - ev || q.y() > D.v1 + ev) return true;
        }
        return false;
    };
    for (auto& c : loop.curves)
        for (auto& p : c.points) {
            const double su = 1e-9 * D.pu, sv = 1e-9 * D.pv;
            if ((std::abs(p.y() - D.v0) < sv && D.poleV0) || (std::abs(p.y() - D.v1) < sv && D.poleV1))
                p.x() = std::clamp(p.x(), D.u0, D.u1);
            if ((std::abs(p.x() - D.u0) < su && D.poleU0) || (std::abs(p.x() - D.u1) < su && D.poleU1))
                p.y() = std::clamp(p.y(), D.v0, D.v1);
        }
    for (auto& c : loop.curves)
        if (leaves(c))
            for (auto& p : c.points) {
                if (p.x() < D.u0 && p.x() > D.u0 - overshoot) p.x() = D.u0;
                if (p.x() > D.u1 && p.x() < D.u1 + overshoot) p.x() = D.u1;
                if (p.y() < D.v0 && p.y() > D.v0 - overshoot) p.y() = D.v0;
                if (p.y() > D.v1 && p.y() < D.v1 + overshoot) p.y() = D.v1;
            }
}

}  // namespace

namespace detail {

/// Puts the trims of a face on a closed surface together: each curve of a loop is
/// moved by whole periods to start where the previous one ended (pcurves on either
/// side of a seam), the loop into the domain; then gaps within the file's tolerance
/// (1e-3 of the domain) are closed by moving end control points — clamped B-splines
/// end at their end control points, so this closes them exactly — and control points
/// up to 2 % outside the domain are pulled onto it.
void tidyTrims(Patch& patch, bool closedU, bool closedV, double u0, double u1, double v0, double v1, double faceTolerance) {
    TrimDomain D{u0, u1, v0, v1, u1 - u0, v1 - v0, closedU, closedV};
    const double tol = 1e-3 * std::hypot(D.pu, D.pv);
    // Pcurves reach past the surface's domain by up to about 1 % in real files.
    const double overshoot = 2e-2 * std::hypot(D.pu, D.pv);
    const PointFunction surfaceAt = pointsOf(patch.surface);
    const double tiny = 1e-9 * controlDiagonal(patch.surface);
    auto collapsed = [&](bool alongU, double w) {
        return collapsedAt(surfaceAt, alongU, w, alongU ? u0 : v0, alongU ? u1 : v1, tiny);
    };
    D.poleV0 = collapsed(true, v0);
    D.poleV1 = collapsed(true, v1);
    D.poleU0 = collapsed(false, u0);
    D.poleU1 = collapsed(false, u1);
    const double tol3 = std::max(1e-5 * controlDiagonal(patch.surface), 2.0 * faceTolerance);
    for (auto& loop : patch.trims) {
        chainLoop(loop, D, tol);
        moveIntoDomain(loop, D);
        closeGaps(loop, patch.surface, tol, tol3);
        pullOntoDomain(loop, D, overshoot);
    }
}

}  // namespace detail

bool isCadFile(const std::string& path) {
    const std::string e = lower(std::filesystem::path(path).extension().string());
    return e == ".step" || e == ".stp" || e == ".iges" || e == ".igs" || e == ".brep";
}

namespace {

/// Collects Open CASCADE's failure messages (a parse error's line and reason) for
/// our error, instead of printing them; the messenger's printers are restored after.
class CapturePrinter : public Message_Printer {
public:
    std::string text;

protected:
    void send(const TCollection_AsciiString& s, const Message_Gravity g) const override {
        if (g < Message_Fail) return;
        std::string line = s.ToCString();
        const auto b = line.find_first_not_of(" *"), e = line.find_last_not_of(" *\n");
        if (b == std::string::npos) return;
        line = line.substr(b, e - b + 1);
        auto& t = const_cast<std::string&>(text);
        if (t.size() < 400) t += (t.empty() ? "" : "; ") + line;
    }
};

class CaptureMessages {
public:
    CaptureMessages() : printer_(new CapturePrinter) {
        auto& printers = Message::DefaultMessenger()->ChangePrinters();
        saved_ = printers;
        printers.Clear();
        printers.Append(printer_);
    }
    ~CaptureMessages() { Message::DefaultMessenger()->ChangePrinters() = saved_; }
    std::string text() const { return printer_->text; }

private:
    Handle(CapturePrinter) printer_;
    Message_SequenceOfPrinters saved_;
};

std::string readError(const CaptureMessages& m) {
    const std::string t = m.text();
    return t.empty() ? std::string("a read error") : "a read error (" + t + ")";
}

}  // namespace

namespace {

/// Cuts closed faces by turnSplits() (a quarter turn at most per piece), as Open
/// CASCADE's shape healing splits faces: its FaceDivide asks a SplitSurface tool where
/// to cut, rebuilds the wires on the pieces (ShapeFix_ComposeShell) and splits the
/// neighbours' edges where a cut ends on them, so the shape stays watertight. B-spline
/// pieces are segments of the face's surface: the same (u,v).
class TurnSplitSurface : public ShapeUpgrade_SplitSurface {
public:
    std::set<const Geom_Surface*> surfaces;  ///< surfaces of the faces that may be cut
    double tolerance = 0.0;                  ///< closure, a length

    void Compute(const Standard_Boolean) override {
        if (!surfaces.count(mySurface.get())) return;
        const Handle(Geom_Surface) g = mySurface;
        const PointFunction at = [&](double u, double v) {
            const gp_Pnt q = g->Value(u, v);
            return Eigen::Vector3d(q.X(), q.Y(), q.Z());
        };
        const ParameterBox box{myUSplitValues->First(), myUSplitValues->Last(), myVSplitValues->First(),
                               myVSplitValues->Last()};
        std::vector<double> knotsU, knotsV;
        if (auto bs = Handle(Geom_BSplineSurface)::DownCast(g)) {
            for (int i = 1; i <= bs->NbUKnots(); ++i) knotsU.push_back(bs->UKnot(i));
            for (int i = 1; i <= bs->NbVKnots(); ++i) knotsV.push_back(bs->VKnot(i));
        }
        const bool closed = closedOver(at, true, box, tolerance) || closedOver(at, false, box, tolerance);
        // An open face is cut only around a pole it runs around wider than the flattening
        // welds at one point, and only where its meridians (away from the pole) turn more
        // than a quarter turn too — doubly curved that far, as half a sphere between two
        // meridians, it does not flatten well whole —, into pieces within the weld. A
        // cone's generators are straight: cones and domes flatten whole
        // (docs/closed-faces.md).
        const int aroundPole = static_cast<int>(std::lround(2.0 * M_PI / kWeldPoleAngle));
        auto pole = [&](bool alongU, double w) {  // the box's edge at w, across alongU, one point
            return collapsedAt(at, alongU, w, alongU ? box.u0 : box.v0, alongU ? box.u1 : box.v1, tolerance);
        };
        std::vector<double> cuts[2];  // along u, along v
        for (bool alongU : {true, false}) {
            if (closed) cuts[!alongU] = turnSplits(at, alongU, box, 4, alongU ? knotsU : knotsV);
            else if ((alongU ? pole(true, box.v0) || pole(true, box.v1) : pole(false, box.u0) || pole(false, box.u1)) &&
                     !turnSplits(at, !alongU, box, 4, alongU ? knotsV : knotsU).empty())
                cuts[!alongU] = turnSplits(at, alongU, box, aroundPole, alongU ? knotsU : knotsV);
        }
        if (cuts[0].empty() && cuts[1].empty()) return;
        for (bool alongU : {true, false}) {
            Handle(TColStd_HSequenceOfReal) values = new TColStd_HSequenceOfReal;
            for (double t : cuts[!alongU]) values->Append(t);
            if (alongU) SetUSplitValues(values);
            else SetVSplitValues(values);
        }
    }
};

struct ClosedSplit {
    TopoDS_Shape shape;                           ///< the shape with its closed faces cut
    std::vector<std::vector<TopoDS_Face>> pieces;  ///< per face of the input: what it became
    std::vector<bool> merged;  ///< per face of the input: a small edge of its pieces merged away
};

/// Edges of the cut shape shorter than this share of the model's size are merged away
/// (splitClosedFaces).
constexpr double kSmallCutEdge = 1e-5;

/// The shape with every closed face of `faces` that read (`read[fi]`, 1-based) and is
/// not to be kept whole cut into pieces; nothing when no face is cut, or when Open
/// CASCADE fails (the faces stay whole). `periodic[fi]`: the file's own surface of the face
/// closes or is periodic (a sphere, a torus, a periodic B-spline), though the face's
/// converted one may not. `mergeSmallEdges`: edges shorter than kSmallCutEdge of the model
/// merged away after the cuts.
std::optional<ClosedSplit> splitClosedFaces(const TopoDS_Shape& shape, const std::vector<TopoDS_Face>& faces,
                                            const std::vector<std::optional<Patch>>& read,
                                            const std::vector<bool>& keepWhole, const std::vector<bool>& periodic,
                                            double modelSize, bool mergeSmallEdges) {
    Handle(TurnSplitSurface) tool = new TurnSplitSurface;
    tool->tolerance = 1e-7 * modelSize;
    std::set<const Geom_Surface*> kept;  // surfaces of faces kept whole (faces may share one)
    for (std::size_t k = 0; k < faces.size(); ++k) {
        TopLoc_Location loc;
        const Geom_Surface* g = BRep_Tool::Surface(faces[k], loc).get();
        if (keepWhole[k + 1]) kept.insert(g);
    }
    // Faces that may be cut: those of closed or periodic surfaces. Open faces of other
    // surfaces are not cut around a pole: Open CASCADE meshes such a cut with slivers at
    // the pole (docs/closed-faces.md).
    for (std::size_t k = 0; k < faces.size(); ++k) {
        if (!read[k + 1] || keepWhole[k + 1]) continue;
        TopLoc_Location loc;
        const Handle(Geom_Surface) g = BRep_Tool::Surface(faces[k], loc);
        if (!g.IsNull() && (periodic[k + 1] || g->IsUClosed() || g->IsVClosed() || g->IsUPeriodic() ||
                            g->IsVPeriodic() || closedDirection(read[k + 1]->surface, true, 1e-6) ||
                            closedDirection(read[k + 1]->surface, false, 1e-6)))
            if (!kept.count(g.get())) tool->surfaces.insert(g.get());
    }
    if (tool->surfaces.empty()) return std::nullopt;
    try {
        CaptureMessages quiet;
        Handle(ShapeUpgrade_FaceDivide) faceTool = new ShapeUpgrade_FaceDivide;
        faceTool->SetSplitSurfaceTool(tool);
        // Where a cut ends on an edge, the edge is split where the cut meets it (by
        // projection), not by the default linear transfer of parameters between its pcurve
        // and its 3D curve, which after the NURBS conversion need not run alike.
        Handle(ShapeUpgrade_WireDivide) wireTool = new ShapeUpgrade_WireDivide;
        wireTool->SetTransferParamTool(new ShapeAnalysis_TransferParametersProj);
        faceTool->SetWireDivideTool(wireTool);
        ShapeUpgrade_ShapeDivide divide(shape);
        divide.SetSplitFaceTool(faceTool);
        divide.SetPrecision(Precision::Confusion());
        divide.SetMaxTolerance(1e-4 * modelSize);
        if (!divide.Perform() || divide.Status(ShapeExtend_FAIL)) return std::nullopt;
        // The pieces as the context makes them (each call of Apply on a face whose edges
        // changed builds a new face, sharing the recorded edges), and the shape meshed
        // made of exactly these.
        ClosedSplit out;
        const Handle(ShapeBuild_ReShape) context = divide.GetContext();
        // Neighbouring faces cut at one turn of their own surfaces (each parametrised and
        // converted its own way) may end their cuts on the edge between them a hair apart (the
        // knob written as STEP): the edge keeps a piece that short, which the mesher makes a
        // needle between the two nodes, its UVs over its neighbour's.
        // Such edges of the cut faces' pieces are dropped, their ends merged into one vertex
        // (and so in the neighbours that share them), where the faces kept whole beside them
        // keep their boundaries exactly (trj3's faces 108 and 117, meshed on their own grid,
        // stretched at a merged vertex) and no other face's edge changes (a box 0.1 µm thick
        // keeps its sides). On a copy: the fix raises shared tolerances in place, which the
        // shape as cut (and the next attempt's) must not see.
        const int nf = static_cast<int>(faces.size());
        std::vector<TopoDS_Shape> result(nf);
        for (int k = 0; k < nf; ++k) result[k] = context->Apply(faces[k]);
        out.merged.assign(nf, false);
        if (mergeSmallEdges) try {
                BRep_Builder b;
                TopoDS_Compound divided;
                b.MakeCompound(divided);
                for (const TopoDS_Shape& r : result) b.Add(divided, r);
                BRepBuilderAPI_Copy copy(divided, Standard_False);
                std::vector<TopoDS_Shape> copied(nf);
                for (int k = 0; k < nf; ++k) copied[k] = copy.ModifiedShape(result[k]);
                // One shell (a compound's members would be fixed one by one, apart from their
                // neighbours).
                TopoDS_Shell cutFaces;
                b.MakeShell(cutFaces);
                for (int k = 0; k < nf; ++k)
                    if (context->IsRecorded(faces[k]))
                        for (TopExp_Explorer ex(copied[k], TopAbs_FACE); ex.More(); ex.Next())
                            b.Add(cutFaces, ex.Current());
                ShapeFix_Wireframe small(cutFaces);
                small.SetPrecision(kSmallCutEdge * modelSize);
                small.ModeDropSmallEdges() = Standard_True;
                bool merged = small.FixSmallEdges();
                auto tolerance = [](const TopoDS_Shape& x) {
                    return x.ShapeType() == TopAbs_VERTEX ? BRep_Tool::Tolerance(TopoDS::Vertex(x))
                                                          : BRep_Tool::Tolerance(TopoDS::Edge(x));
                };
                auto same = [&](const TopoDS_Shape& a, const TopoDS_Shape& c, TopAbs_ShapeEnum type) {
                    TopExp_Explorer x(a, type), y(c, type);
                    for (; x.More() && y.More(); x.Next(), y.Next())
                        if (tolerance(x.Current()) != tolerance(y.Current())) return false;
                    return x.More() == y.More();
                };
                for (int k = 0; k < nf && merged; ++k)
                    if (!context->IsRecorded(faces[k]))
                        merged = small.Context()->Apply(copied[k]).IsSame(copied[k]) &&
                                 same(result[k], copied[k], TopAbs_VERTEX) && same(result[k], copied[k], TopAbs_EDGE);
                // Each piece as merged, oriented as cut (the copy's pieces come out forward; a
                // face's orientation is its outside, by which the mesh is wound).
                if (merged)
                    for (int k = 0; k < nf; ++k) {
                        TopoDS_Compound pieces;
                        b.MakeCompound(pieces);
                        TopExp_Explorer cut(result[k], TopAbs_FACE);
                        for (TopExp_Explorer ex(copied[k], TopAbs_FACE); ex.More() && cut.More();
                             ex.Next(), cut.Next()) {
                            const TopoDS_Shape m = small.Context()->Apply(ex.Current());
                            out.merged[k] = out.merged[k] || !m.IsSame(ex.Current());
                            b.Add(pieces, m.Oriented(cut.Current().Orientation()));
                        }
                        result[k] = pieces;
                    }
            } catch (const Standard_Failure&) {
                out.merged.assign(nf, false);  // the pieces as cut
            }
        BRep_Builder builder;
        TopoDS_Compound all;
        builder.MakeCompound(all);
        bool any = false;
        for (int k = 0; k < nf; ++k) {
            std::vector<TopoDS_Face> pieces;
            for (TopExp_Explorer ex(result[k], TopAbs_FACE); ex.More(); ex.Next()) {
                pieces.push_back(TopoDS::Face(ex.Current()));
                builder.Add(all, pieces.back());
            }
            if (pieces.empty()) return std::nullopt;  // a face lost: keep the shape as it was
            any = any || pieces.size() > 1;
            out.pieces.push_back(std::move(pieces));
        }
        if (!any) return std::nullopt;
        out.shape = all;
        return out;
    } catch (const Standard_Failure&) {
        return std::nullopt;
    }
}

/// Millimetres: the STEP and IGES readers convert to them; a BRep has no unit and is taken
/// in millimetres like the others.
constexpr double kMetresPerUnit = 0.001;

/// The file's shape as Open CASCADE reads it, with the document's faces and their styles
/// (names, colours) and the format in `out`; fails naming the file for anything it cannot
/// read.
TopoDS_Shape loadShape(const std::string& path, CadImport& out, TopTools_IndexedMapOfShape& styledFaces,
                       std::vector<FaceStyle>& styles) {
    if (!std::filesystem::exists(path)) fail(path, "an existing CAD file", "no such file");
    if (std::filesystem::is_directory(path)) fail(path, "a CAD file", "a directory");
    if (std::filesystem::file_size(path) == 0) fail(path, "a CAD file", "an empty file (0 bytes)");
    const std::string e = lower(std::filesystem::path(path).extension().string());
    CaptureMessages messages;
    TopoDS_Shape shape;
    try {
        if (e == ".step" || e == ".stp" || e == ".iges" || e == ".igs") {
            const bool step = e == ".step" || e == ".stp";
            out.format = step ? "STEP" : "IGES";
            const std::string what = step ? "a STEP file Open CASCADE can read" : "an IGES file Open CASCADE can read";
            Handle(TDocStd_Document) doc;
            XCAFApp_Application::GetApplication()->NewDocument("MDTV-XCAF", doc);
            bool done = false;
            if (step) {
                STEPCAFControl_Reader reader;
                reader.SetColorMode(true);
                reader.SetNameMode(true);
                if (reader.ReadFile(path.c_str()) != IFSelect_RetDone) fail(path, what, readError(messages));
                done = reader.Transfer(doc);
            } else {
                IGESCAFControl_Reader reader;
                reader.SetColorMode(true);
                reader.SetNameMode(true);
                if (reader.ReadFile(path.c_str()) != IFSelect_RetDone) fail(path, what, readError(messages));
                done = reader.Transfer(doc);
            }
            if (done) shape = documentShape(doc, styledFaces, styles);
            XCAFApp_Application::GetApplication()->Close(doc);
        } else if (e == ".brep") {
            out.format = "BRep";
            BRep_Builder builder;
            if (!BRepTools::Read(shape, path.c_str(), builder))
                fail(path, "a BRep file Open CASCADE can read", readError(messages));
        } else {
            fail(path, "a .step, .stp, .iges, .igs or .brep file", "extension '" + e + "'");
        }
    } catch (const Standard_Failure& f) {
        fail(path, "a CAD file Open CASCADE can read", std::string("Open CASCADE failed: ") + f.GetMessageString());
    }
    if (shape.IsNull()) fail(path, "a " + out.format + " file with faces", "nothing transferred (e.g. a tessellated-only file)");
    return shape;
}

/// Every face as NURBS (analytic faces converted; pcurves become B-splines too): the
/// converted shape, and the converter where it ran (faces are converted one by one later
/// where it did not).
struct NurbsShape {
    TopoDS_Shape shape;
    std::unique_ptr<BRepBuilderAPI_NurbsConvert> conv;
};

NurbsShape convertToNurbs(const TopoDS_Shape& shape) {
    NurbsShape out;
    out.shape = shape;
    try {
        out.conv = std::make_unique<BRepBuilderAPI_NurbsConvert>(shape, Standard_True);
        if (out.conv->IsDone()) out.shape = out.conv->Shape();
        else out.conv.reset();
    } catch (const Standard_Failure&) {
        out.conv.reset();  // keep the original shape
    }
    return out;
}

/// The converted face of each of the file's faces (1-based `faces`, 0-based result),
/// oriented as the file's face in its shell (ModifiedShape gives it forward): the pcurves'
/// directions and the kept side follow from it.
std::vector<TopoDS_Face> convertedFaces(const NurbsShape& n, const TopTools_IndexedMapOfShape& faces) {
    std::vector<TopoDS_Face> out;
    for (int fi = 1; fi <= faces.Extent(); ++fi) {
        TopoDS_Shape f = faces(fi);
        try {
            if (n.conv) f = n.conv->ModifiedShape(f).Oriented(faces(fi).Orientation());
        } catch (const Standard_Failure&) {
        }
        out.push_back(TopoDS::Face(f));
    }
    return out;
}

/// For repairPcurves: which of the file's edges each converted one is.
TopTools_DataMapOfShapeShape originalEdges(const TopoDS_Shape& shape, const NurbsShape& n) {
    TopTools_DataMapOfShapeShape originalEdge;
    if (!n.conv) return originalEdge;
    TopTools_IndexedMapOfShape edges;
    TopExp::MapShapes(shape, TopAbs_EDGE, edges);
    for (int k = 1; k <= edges.Extent(); ++k) {
        try {
            const TopoDS_Shape e = n.conv->ModifiedShape(edges(k));
            if (!e.IsNull() && !originalEdge.IsBound(e)) originalEdge.Bind(e, edges(k));
        } catch (const Standard_Failure&) {
        }
    }
    return originalEdge;
}

/// One trim loop of `face` from its wire: the pcurves in the order the wire explorer walks
/// them, or, where it stops short (a pcurve ending short of its vertex at a pole), the
/// wire's edges chained by where their ends are in 3D.
TrimLoop wireLoop(const TopoDS_Face& face, const TopoDS_Wire& wire, bool outer, const NurbsSurface& surface) {
    TrimLoop loop;
    loop.outer = outer;
    // An edge collapsed to a point (a pole) is kept where it runs in (u,v), so
    // it keeps the loop from jumping a period there; `poles = false` leaves
    // them out (tidyTrims then joins the ends along the pole).
    auto curveOf = [&](const TopoDS_Edge& edge, TopAbs_Orientation orientation, NurbsCurve2& out, bool poles) {
        if (!poles && BRep_Tool::Degenerated(edge)) return false;
        double a, b;
        Handle(Geom2d_Curve) pc = BRep_Tool::CurveOnSurface(edge, face, a, b);
        if (pc.IsNull()) return false;
        if (BRep_Tool::Degenerated(edge) && std::abs(b - a) < 1e-12) return false;
        if (!pc->IsPeriodic()) {  // parameters a hair outside the curve's range occur
            a = std::max(a, pc->FirstParameter());
            b = std::min(b, pc->LastParameter());
        }
        if (!(b > a)) return false;
        Handle(Geom2d_BSplineCurve) bc =
            Geom2dConvert::CurveToBSplineCurve(new Geom2d_TrimmedCurve(pc, a, b));
        if (orientation == TopAbs_REVERSED) bc->Reverse();
        out = toCurve(bc);
        return true;
    };
    int edges = 0, explored = 0;
    for (TopoDS_Iterator it(wire); it.More(); it.Next()) ++edges;
    for (BRepTools_WireExplorer ex(wire, face); ex.More(); ex.Next()) {
        NurbsCurve2 c;
        ++explored;
        // The way the explorer walks the edge (from the vertex it arrived at,
        // which mends wires whose edges say otherwise); where both ends of a
        // curve are one vertex (every edge of a full torus) that says nothing,
        // and the edge's own orientation in the wire does. Poles keep the
        // explorer's way: tidyTrims joins what they leave open along the pole.
        TopoDS_Vertex first, last;
        TopExp::Vertices(ex.Current(), first, last);
        const bool loopEdge = !first.IsNull() && first.IsSame(last) && !BRep_Tool::Degenerated(ex.Current());
        const TopAbs_Orientation way = loopEdge ? ex.Current().Orientation() : ex.Orientation();
        if (curveOf(ex.Current(), way, c, true)) loop.curves.push_back(std::move(c));
    }
    if (explored < edges) {
        // The explorer stops where a wire does not connect in (u,v) (a pcurve
        // ending short of its vertex at a pole): chain the wire's edges by where
        // their ends are in 3D instead (in (u,v) among those at one point), poles
        // left out (at a pole every end is at one point).
        std::vector<NurbsCurve2> rest;
        for (TopoDS_Iterator it(wire); it.More(); it.Next()) {
            NurbsCurve2 c;
            if (curveOf(TopoDS::Edge(it.Value()), it.Value().Orientation(), c, false)) rest.push_back(std::move(c));
        }
        const double same = 1e-7 * controlDiagonal(surface);
        loop.curves.clear();
        if (!rest.empty()) {
            loop.curves.push_back(std::move(rest.front()));
            rest.erase(rest.begin());
        }
        while (!rest.empty()) {
            const Eigen::Vector2d end = loop.curves.back().points.back();
            const Eigen::Vector3d at = surface.evaluatePoint(end.x(), end.y());
            std::size_t best = 0;
            double best3 = 1e300, best2 = 1e300;
            for (std::size_t k = 0; k < rest.size(); ++k) {
                const Eigen::Vector2d st = rest[k].points.front();
                const double d3 = (surface.evaluatePoint(st.x(), st.y()) - at).norm(), d2 = (st - end).norm();
                if (d3 < best3 - same || (d3 <= best3 + same && d2 < best2)) {
                    best = k;
                    best3 = std::min(d3, best3);
                    best2 = d2;
                }
            }
            loop.curves.push_back(std::move(rest[best]));
            rest.erase(rest.begin() + static_cast<long>(best));
        }
    }
    return loop;
}

/// Pcurves of a closed face may lie a period away from the (now open) domain: moved onto
/// it (tidyTrims); a face whose trim is then its whole domain is left untrimmed.
void tidyFaceTrims(Patch& patch, const TopoDS_Face& face, bool closedU, bool closedV, double u0, double u1, double v0,
                   double v1) {
    double faceTolerance = 0.0;  // the largest tolerance of the face's vertices
    for (TopExp_Explorer vx(face, TopAbs_VERTEX); vx.More(); vx.Next())
        faceTolerance = std::max(faceTolerance, BRep_Tool::Tolerance(TopoDS::Vertex(vx.Current())));
    detail::tidyTrims(patch, closedU, closedV, u0, u1, v0, v1, faceTolerance);
    Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e300), hi = -lo;
    for (const auto& l : patch.trims)
        for (const auto& c : l.curves)
            for (const auto& p : c.points) {
                lo = lo.cwiseMin(p);
                hi = hi.cwiseMax(p);
            }
    // A face whose trim is its whole domain is untrimmed: one loop spanning the
    // domain, every curve of it lying on one edge of the domain (a trapezoid
    // spans the domain too, with slanted sides).
    const double du = 1e-7 * (u1 - u0), dv = 1e-7 * (v1 - v0);
    auto onDomainEdge = [&](const NurbsCurve2& c) {
        auto all = [&](auto pred) { return std::all_of(c.points.begin(), c.points.end(), pred); };
        return all([&](const Eigen::Vector2d& q) { return std::abs(q.x() - u0) < du; }) ||
               all([&](const Eigen::Vector2d& q) { return std::abs(q.x() - u1) < du; }) ||
               all([&](const Eigen::Vector2d& q) { return std::abs(q.y() - v0) < dv; }) ||
               all([&](const Eigen::Vector2d& q) { return std::abs(q.y() - v1) < dv; });
    };
    if (patch.trims.size() == 1 && std::abs(lo.x() - u0) < du && std::abs(hi.x() - u1) < du &&
        std::abs(lo.y() - v0) < dv && std::abs(hi.y() - v1) < dv &&
        std::all_of(patch.trims[0].curves.begin(), patch.trims[0].curves.end(), onDomainEdge))
        patch.trims.clear();
}

/// Reads one face (or a piece of one) as a patch, or nothing with the reason.
class FaceReader {
public:
    FaceReader(const TopTools_IndexedMapOfShape& faces, const TopTools_IndexedMapOfShape& styledFaces,
               const std::vector<FaceStyle>& styles, const TopTools_DataMapOfShapeShape& originalEdge, double modelSize,
               CadImport& out)
        : faces_(faces), styledFaces_(styledFaces), styles_(styles), originalEdge_(originalEdge), modelSize_(modelSize),
          out_(out) {}

    /// `entry` is its place in the cut shape's faces (1-based; -1 for a face of the file
    /// itself, as Patch::shapeFace), `piece` what its name says of the piece. With `repair`, a
    /// face with a pcurve off its edge or a seam open in (u,v) gets its pcurves rebuilt where
    /// the NURBS conversion broke them (repairPcurves) before it is read, and a face that does
    /// not validate gets them checked and rebuilt again and is read once more.
    std::optional<Patch> read(const TopoDS_Face& face, int fi, int entry, const std::string& piece, bool repair,
                              std::string& why) const {
        try {
            Handle(Geom_BSplineSurface) bs = faceSurface(face, why);
            if (bs.IsNull()) return std::nullopt;
            Patch patch;
            std::vector<Problem> problems;
            // A face that reads may still carry a pcurve off its edge or a seam open in (u,v)
            // (tidyTrims is lenient where Open CASCADE is not): its face division and mesher
            // follow the shape's pcurves, so those are rebuilt before it is read.
            if (repair) try {
                    if (seamOnOneSide(face) || strayPcurve(face, modelSize_))
                        out_.repairedPcurves += repairPcurves(face, TopoDS::Face(faces_(fi)), originalEdge_, modelSize_);
                } catch (const Standard_Failure&) {
                    // the checks below decide, as for any face
                }
            for (int attempt = 0;; ++attempt) {
                bool failed = false;
                try {
                    patch = Patch();
                    patch.surface = toSurface(bs);
                    // Closed as Open CASCADE says, or as the converted surface evaluates (to 1e-6).
                    const bool closedU = bs->IsUClosed() || closedDirection(patch.surface, true, 1e-6);
                    const bool closedV = bs->IsVClosed() || closedDirection(patch.surface, false, 1e-6);
                    describe(patch, face, fi, entry, piece);
                    double u0, u1, v0, v1;
                    bs->Bounds(u0, u1, v0, v1);
                    const TopoDS_Wire outer = BRepTools::OuterWire(face);
                    for (TopExp_Explorer w(face, TopAbs_WIRE); w.More(); w.Next()) {
                        const TopoDS_Wire wire = TopoDS::Wire(w.Current());
                        TrimLoop loop = wireLoop(face, wire, wire.IsSame(outer), patch.surface);
                        if (!loop.curves.empty()) patch.trims.push_back(std::move(loop));
                    }
                    if (!patch.trims.empty()) tidyFaceTrims(patch, face, closedU, closedV, u0, u1, v0, v1);
                    problems = validatePatch(patch, static_cast<int>(out_.model.patches.size()));
                } catch (const Standard_Failure&) {
                    // A pcurve Open CASCADE cannot work with (its bounds throw on a B-spline
                    // pcurve the NURBS conversion of a STEP face broke): repaired like one that
                    // misses its edge, then read once more.
                    if (attempt > 0 || !repair) throw;
                    failed = true;
                }
                if ((problems.empty() && !failed) || attempt > 0) break;
                const int rebuilt = repair ? repairPcurves(face, TopoDS::Face(faces_(fi)), originalEdge_, modelSize_) : 0;
                if (rebuilt == 0) break;
                out_.repairedPcurves += rebuilt;
            }
            if (!problems.empty()) {
                why = problems.front().message();
                return std::nullopt;
            }
            return patch;
        } catch (const Standard_Failure& f) {
            why = std::string("Open CASCADE failed: ") + f.GetMessageString();
            return std::nullopt;
        }
    }

private:
    /// Its name (the document's, with the face number and the piece), colour and place.
    void describe(Patch& patch, const TopoDS_Face& face, int fi, int entry, const std::string& piece) const {
        patch.name = "face " + std::to_string(fi) + piece;
        const int si = styledFaces_.IsEmpty() ? 0 : styledFaces_.FindIndex(faces_(fi));
        if (si > 0) {
            if (!styles_[si].name.empty()) patch.name = styles_[si].name + " / " + patch.name;
            patch.hasColour = styles_[si].hasColour;
            patch.colour = styles_[si].colour;
        }
        patch.sourceId = fi;
        patch.shapeFace = entry;
        patch.reversed = face.Orientation() == TopAbs_REVERSED;
    }

    const TopTools_IndexedMapOfShape& faces_;
    const TopTools_IndexedMapOfShape& styledFaces_;
    const std::vector<FaceStyle>& styles_;
    const TopTools_DataMapOfShapeShape& originalEdge_;
    double modelSize_;
    CadImport& out_;
};

/// What is meshed: the faces, or their pieces where closed faces were cut.
struct Entries {
    TopoDS_Shape shape;
    std::vector<TopoDS_Face> faces;
    std::vector<int> faceOf;                   ///< per entry: its face of the file (1-based)
    std::vector<std::optional<Patch>> patchOf;  ///< per entry: its patch, or none (skipped)
};

/// Closed faces (a full sphere, torus, cylinder, cone) cut in the shape itself, so that the
/// mesher meets the cuts as edges, each piece the face's own NURBS on its part of the domain
/// (same (u,v)); pieces read like faces. Where a piece whose small edges were merged away
/// does not read, the faces are cut again without merging; a face whose pieces as cut do not
/// all read is kept whole, and the others are cut again.
Entries cutClosedFaces(const TopoDS_Shape& nurbsShape, const std::vector<TopoDS_Face>& converted,
                       const TopTools_IndexedMapOfShape& faces, const std::vector<std::optional<Patch>>& whole,
                       double modelSize, const FaceReader& reader, CadImport& out) {
    TopoDS_Shape nurbs = nurbsShape;
    std::vector<TopoDS_Face> entries(converted);
    std::vector<int> faceOfEntry(faces.Extent());
    for (int fi = 1; fi <= faces.Extent(); ++fi) faceOfEntry[fi - 1] = fi;
    std::vector<std::optional<Patch>> patchOfEntry(whole.begin() + 1, whole.end());
    std::vector<bool> keepWhole(faces.Extent() + 1, false);
    std::vector<bool> periodicInFile(faces.Extent() + 1, false);
    for (int fi = 1; fi <= faces.Extent(); ++fi) {
        Handle(Geom_Surface) g = BRep_Tool::Surface(TopoDS::Face(faces(fi)));
        if (auto t = Handle(Geom_RectangularTrimmedSurface)::DownCast(g)) g = t->BasisSurface();
        periodicInFile[fi] = !g.IsNull() && (g->IsUClosed() || g->IsVClosed() || g->IsUPeriodic() || g->IsVPeriodic());
    }
    bool mergeSmall = true;
    for (int attempt = 0; attempt <= faces.Extent() + 1; ++attempt) {  // one face kept whole per attempt, one without merging
        const auto split = splitClosedFaces(nurbs, converted, whole, keepWhole, periodicInFile, modelSize, mergeSmall);
        if (!split) break;
        std::vector<TopoDS_Face> e2;
        std::vector<int> f2;
        std::vector<std::optional<Patch>> p2;
        int failed = 0, faceSplits = 0;
        for (int fi = 1; fi <= faces.Extent() && !failed; ++fi) {
            const std::vector<TopoDS_Face>& pieces = split->pieces[fi - 1];
            if (pieces.size() > 1) ++faceSplits;
            for (std::size_t j = 0; j < pieces.size() && !failed; ++j) {
                e2.push_back(pieces[j]);
                f2.push_back(fi);
                if (!whole[fi]) {
                    p2.emplace_back();
                    continue;
                }
                const std::string name = pieces.size() > 1
                    ? " [" + std::to_string(j + 1) + "/" + std::to_string(pieces.size()) + "]" : "";
                std::string why;
                p2.push_back(reader.read(pieces[j], fi, static_cast<int>(e2.size()), name, true, why));
                if (!p2.back()) {
                    failed = fi;
                    out.splitNotes.push_back("face " + std::to_string(fi) + " kept whole: its piece " +
                                             std::to_string(j + 1) + " of " + std::to_string(pieces.size()) +
                                             " did not read (" + why + ")");
                }
            }
        }
        if (failed && split->merged[failed - 1]) {
            out.splitNotes.pop_back();  // perhaps not the face's own: try its pieces as cut
            mergeSmall = false;
            continue;
        }
        if (failed) {
            keepWhole[failed] = true;
            continue;
        }
        nurbs = split->shape;
        entries = std::move(e2);
        faceOfEntry = std::move(f2);
        patchOfEntry = std::move(p2);
        out.splitFaces = faceSplits;
        break;
    }
    return {nurbs, std::move(entries), std::move(faceOfEntry), std::move(patchOfEntry)};
}

/// The entries' patches into `out.model`, and its topology: faces that share an edge (an
/// edge met twice by one face is its seam), within the edge's tolerance.
void addPatches(Entries& e, CadImport& out) {
    const TopoDS_Shape& nurbs = e.shape;
    const std::vector<TopoDS_Face>& entries = e.faces;
    const std::vector<int>& faceOfEntry = e.faceOf;
    std::vector<std::optional<Patch>>& patchOfEntry = e.patchOf;
    std::vector<int> patchOf(entries.size() + 1, -1);  // entry (1-based) -> patch
    TopTools_IndexedMapOfShape converted;              // entry face -> entry index
    std::set<int> trimmed;  // faces with a trimmed patch (a face or one of its pieces)
    for (std::size_t k = 0; k < entries.size(); ++k) {
        converted.Add(entries[k]);
        if (!patchOfEntry[k]) continue;
        if (patchOfEntry[k]->isTrimmed()) trimmed.insert(faceOfEntry[k]);
        patchOf[k + 1] = static_cast<int>(out.model.patches.size());
        out.model.patches.push_back(std::move(*patchOfEntry[k]));
    }
    out.trimmedFaces = static_cast<int>(trimmed.size());
    TopTools_IndexedDataMapOfShapeListOfShape edgeFaces;
    TopExp::MapShapesAndAncestors(nurbs, TopAbs_EDGE, TopAbs_FACE, edgeFaces);
    out.model.topologyKnown = true;
    for (int k = 1; k <= edgeFaces.Extent(); ++k) {
        if (BRep_Tool::Degenerated(TopoDS::Edge(edgeFaces.FindKey(k)))) continue;
        std::vector<int> ps;
        for (const TopoDS_Shape& f : edgeFaces(k)) {
            const int k = converted.FindIndex(f);
            if (k > 0 && patchOf[k] >= 0) ps.push_back(patchOf[k]);
        }
        // One face on the edge: a free edge (or its neighbour was skipped). A seam edge
        // lists its face twice: (p, p).
        if (ps.size() == 1) out.model.patches[ps[0]].freeEdges = true;
        std::sort(ps.begin(), ps.end());
        // How far the faces' boundaries may lie apart along the edge: its tolerance, and
        // that of its end vertices (files often put the slack there).
        const TopoDS_Edge& edge = TopoDS::Edge(edgeFaces.FindKey(k));
        double tol = BRep_Tool::Tolerance(edge);
        TopoDS_Vertex v0, v1;
        TopExp::Vertices(edge, v0, v1);
        if (!v0.IsNull()) tol = std::max(tol, BRep_Tool::Tolerance(v0));
        if (!v1.IsNull()) tol = std::max(tol, BRep_Tool::Tolerance(v1));
        for (std::size_t a = 0; a < ps.size(); ++a)
            for (std::size_t b = a + 1; b < ps.size(); ++b) out.model.addAdjacency(ps[a], ps[b], 2.0 * tol);
    }
}

}  // namespace

namespace {

CadImport readCadSteps(const std::string& path) {
    CadImport out;
    TopTools_IndexedMapOfShape styledFaces;  // faces of the document's shape, with their styles
    std::vector<FaceStyle> styles;
    const TopoDS_Shape shape = loadShape(path, out, styledFaces, styles);
    const NurbsShape nurbs = convertToNurbs(shape);
    TopTools_IndexedMapOfShape faces;
    TopExp::MapShapes(shape, TopAbs_FACE, faces);
    out.faces = faces.Extent();
    if (out.faces == 0) fail(path, "a " + out.format + " file with faces", "no face");
    const std::vector<TopoDS_Face> converted = convertedFaces(nurbs, faces);
    const double modelSize = shapeSize(nurbs.shape);
    const TopTools_DataMapOfShapeShape originalEdge = originalEdges(shape, nurbs);
    out.model.metresPerUnit = kMetresPerUnit;
    const FaceReader reader(faces, styledFaces, styles, originalEdge, modelSize, out);
    std::vector<std::optional<Patch>> whole(faces.Extent() + 1);
    std::vector<std::string> skippedWhy(faces.Extent() + 1);
    for (int fi = 1; fi <= faces.Extent(); ++fi) whole[fi] = reader.read(converted[fi - 1], fi, -1, "", true, skippedWhy[fi]);
    Entries entries = cutClosedFaces(nurbs.shape, converted, faces, whole, modelSize, reader, out);
    for (int fi = 1; fi <= faces.Extent(); ++fi)
        if (!whole[fi]) out.skipped.push_back({fi, skippedWhy[fi]});
    auto cadShape = std::make_shared<CadShape>();
    cadShape->shape = entries.shape;
    cadShape->faces = entries.faces;
    addPatches(entries, out);
    out.shape = cadShape;
    return out;
}

}  // namespace

/// Every Open CASCADE failure a step does not handle itself becomes an error naming the file
/// (a Standard_Failure is no std::exception: uncaught, it would end the process).
CadImport readCad(const std::string& path) {
    try {
        return readCadSteps(path);
    } catch (const Standard_Failure& f) {
        fail(path, "a model Open CASCADE reads to the end", std::string("Open CASCADE failed: ") + f.GetMessageString());
    }
}

namespace {

/// Writes a shape by the path's extension: .brep, .step/.stp or .iges/.igs.
void writeShape(const TopoDS_Shape& shape, const std::string& path) {
    const std::string e = lower(std::filesystem::path(path).extension().string());
    bool ok = false;
    if (e == ".brep") {
        ok = BRepTools::Write(shape, path.c_str());
    } else if (e == ".step" || e == ".stp") {
        CaptureMessages quiet;
        STEPControl_Writer w;
        ok = w.Transfer(shape, STEPControl_AsIs) == IFSelect_RetDone && w.Write(path.c_str()) == IFSelect_RetDone;
    } else if (e == ".iges" || e == ".igs") {
        CaptureMessages quiet;
        IGESControl_Writer w("MM", 1);  // faces as trimmed B-spline surfaces (BRep mode)
        ok = w.AddShape(shape) && w.Write(path.c_str());
    } else {
        fail(path, "a .brep, .step, .stp, .iges or .igs path", "extension '" + e + "'");
    }
    if (!ok) fail(path, "a writable CAD file path", "a write error");
}

/// Builds a shape with Open CASCADE and writes it by the path's extension; an Open
/// CASCADE failure on the way names `what` was being built.
void writeBuilt(const std::string& path, const std::string& what, const std::function<TopoDS_Shape()>& build) {
    try {
        writeShape(build(), path);
    } catch (const Standard_Failure& f) {
        fail(path, what + " built", std::string("Open CASCADE failed: ") + f.GetMessageString());
    }
}

}  // namespace

void writeCadDemoPart(const std::string& path) {
    writeBuilt(path, "the embedded part", []() -> TopoDS_Shape {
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
        return BRepAlgoAPI_Cut(rounded, hole).Shape();
    });
}

namespace {

constexpr int kUnmeshedSamplesPerSpan = 8;

/// Mesh edges shorter than `shortest` collapsed in 3D: the nodes at one end (in every face
/// that has one there) move onto the other end's point, keeping their (u,v), so that
/// dropCollapsed removes the needles such an edge makes — a piece of a B-rep edge left between
/// two cuts that end a hair apart where Open CASCADE's merge of small edges was refused (trj3's
/// face 42: two nodes 3.3e-5 mm apart, a needle 23 mm long whose UVs lay over its neighbour's,
/// with no UV area in single precision). UVs do not change but for the needles removed.
void snapShortEdges(Tessellation& t, double shortest) {
    // Nodes by their exact point: faces on one edge share its nodes' points (meshFacesSteps
    // joins them before).
    std::map<std::array<double, 3>, std::vector<int>> at;
    auto key = [&](int v) {
        const Eigen::Vector3d& q = t.positions[v];
        return std::array<double, 3>{q.x(), q.y(), q.z()};
    };
    for (int v = 0; v < static_cast<int>(t.positions.size()); ++v) at[key(v)].push_back(v);
    for (const auto& tri : t.triangles)
        for (int c = 0; c < 3; ++c) {
            const int i = std::max(tri[c], tri[(c + 1) % 3]), j = std::min(tri[c], tri[(c + 1) % 3]);
            const double d = (t.positions[i] - t.positions[j]).norm();
            if (!(d > 0.0) || !(d < shortest)) continue;
            const auto from = at.find(key(i));
            std::vector<int> moved = std::move(from->second);
            at.erase(from);
            const Eigen::Vector3d target = t.positions[j];
            for (int v : moved) t.positions[v] = target;
            std::vector<int>& into = at[key(j)];
            into.insert(into.end(), moved.begin(), moved.end());
        }
}

/// The (u,v) of `s` nearest `target`, sought from `uv` (Gauss–Newton on |S(u,v) − target|², a
/// few steps, kept in the domain); `uv` itself where no step comes nearer (a pole, a target off
/// the surface's reach).
Eigen::Vector2d nearestParameters(const NurbsSurface& s, const Eigen::Vector2d& uv, const Eigen::Vector3d& target) {
    const auto du = s.domainU(), dv = s.domainV();
    Eigen::Vector2d x = uv, bestX = uv;
    double best = (s.evaluatePoint(uv.x(), uv.y()) - target).norm();
    for (int step = 0; step < 4 && best > 0.0; ++step) {
        const SurfacePoint q = s.evaluate(x.x(), x.y(), 1);
        Eigen::Matrix<double, 3, 2> J;
        J << q.du, q.dv;
        const Eigen::Matrix2d JtJ = J.transpose() * J;
        if (!(std::abs(JtJ.determinant()) > 1e-18 * JtJ.squaredNorm())) break;
        x += JtJ.ldlt().solve(J.transpose() * (target - q.p));
        x = Eigen::Vector2d(std::clamp(x.x(), du[0], du[1]), std::clamp(x.y(), dv[0], dv[1]));
        const double d = (s.evaluatePoint(x.x(), x.y()) - target).norm();
        if (!(d < best)) break;
        best = d;
        bestX = x;
    }
    return bestX;
}

Tessellation meshFacesSteps(const CadShape& cs, const Model& model, double relativeDeflection) {
    Tessellation t;
    const TopoDS_Shape& shape = cs.shape;
    const double diag = shapeSize(shape);
    BRepMesh_IncrementalMesh mesher(shape, relativeDeflection * diag, Standard_False, 0.5, Standard_True);
    const int nFaces = static_cast<int>(cs.faces.size());
    std::vector<int> patchOfFace(nFaces + 1, -1);
    for (std::size_t p = 0; p < model.patches.size(); ++p) {
        const bool piece = model.patches[p].shapeFace >= 0;
        const int fi = piece ? model.patches[p].shapeFace : model.patches[p].sourceId;
        if (fi < 1 || fi > nFaces)
            throw InvalidInput({Problem{static_cast<int>(p), model.patches[p].name, piece ? "shapeFace" : "sourceId",
                                        "a face index in [1, " + std::to_string(nFaces) + "] of the shape",
                                        std::to_string(fi)}});
        patchOfFace[fi] = static_cast<int>(p);
    }
    std::vector<int> faceBase(nFaces + 1, -1);  // first vertex of each meshed face
    Model unmeshed;  // the patches whose face Open CASCADE left without a triangulation
    std::vector<int> unmeshedPatch;
    for (int fi = 1; fi <= nFaces; ++fi) {
        const int patch = patchOfFace[fi];
        if (patch < 0) continue;
        const TopoDS_Face& face = cs.faces[fi - 1];
        TopLoc_Location loc;
        Handle(Poly_Triangulation) tri = BRep_Tool::Triangulation(face, loc);
        if (tri.IsNull() || !tri->HasUVNodes()) {
            unmeshed.patches.push_back(model.patches[patch]);
            unmeshedPatch.push_back(patch);
            continue;
        }
        const int base = static_cast<int>(t.positions.size());
        faceBase[fi] = base;
        const NurbsSurface& s = model.patches[patch].surface;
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
    // A face Open CASCADE's mesher gives no triangles (faces and pieces of sloppy files such
    // as trj3's) would be a hole in the model: its patch is meshed on its own
    // trimmed grid instead (tessellateGrid), not joined to its neighbours' nodes.
    if (!unmeshed.patches.empty()) {
        const Tessellation g = tessellateGrid(unmeshed, kUnmeshedSamplesPerSpan);
        const int base = static_cast<int>(t.positions.size());
        t.positions.insert(t.positions.end(), g.positions.begin(), g.positions.end());
        t.parameters.insert(t.parameters.end(), g.parameters.begin(), g.parameters.end());
        for (int vp : g.vertexPatch) t.vertexPatch.push_back(unmeshedPatch[vp]);
        for (const auto& tri : g.triangles) t.triangles.push_back({base + tri[0], base + tri[1], base + tri[2]});
        for (int tp : g.trianglePatch) t.trianglePatch.push_back(unmeshedPatch[tp]);
    }
    // Watertight: the faces on one edge share its mesh nodes (Open CASCADE's polygons on
    // the triangulations, in the edge's order). Each face evaluated its own surface there,
    // which differs by up to the edge's tolerance; all take the first face's point, so
    // the mesh welds exactly, and each moved node's (u,v) becomes its face's nearest to that
    // point, so that the textures of the faces meeting there are read at one place (a loose
    // file's pcurves put a node's (u,v) up to the edge's tolerance off).
    // Both sides of a seam edge (a closed face) are joined too.
    TopTools_IndexedMapOfShape faceIndex;
    for (const TopoDS_Face& f : cs.faces) faceIndex.Add(f);
    TopTools_IndexedDataMapOfShapeListOfShape edgeFaces;
    TopExp::MapShapesAndAncestors(shape, TopAbs_EDGE, TopAbs_FACE, edgeFaces);
    // A mismatch beyond this is not the same node: 1e-3 of the mesh's size in the model's
    // units (the host's model may be scaled from the shape's millimetres; the shape's own
    // size joined nodes a thousand times too far apart in a model in metres).
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
    for (const Eigen::Vector3d& q : t.positions) {
        lo = lo.cwiseMin(q);
        hi = hi.cwiseMax(q);
    }
    const double joinDistance = t.positions.empty() ? 0.0 : 1e-3 * (hi - lo).norm();
    for (int k = 1; k <= edgeFaces.Extent(); ++k) {
        const TopoDS_Edge& edge = TopoDS::Edge(edgeFaces.FindKey(k));
        if (BRep_Tool::Degenerated(edge)) continue;
        std::vector<std::vector<int>> sides;
        std::vector<int> seen;
        for (const TopoDS_Shape& fs : edgeFaces(k)) {
            const int fi = faceIndex.FindIndex(fs);
            if (fi <= 0 || faceBase[fi] < 0 || std::find(seen.begin(), seen.end(), fi) != seen.end()) continue;
            seen.push_back(fi);
            const TopoDS_Face& face = cs.faces[fi - 1];
            TopLoc_Location loc;
            Handle(Poly_Triangulation) tri = BRep_Tool::Triangulation(face, loc);
            const bool closed = BRep_Tool::IsClosed(edge, face);
            for (const TopoDS_Edge& e : {edge, TopoDS::Edge(edge.Reversed())}) {
                Handle(Poly_PolygonOnTriangulation) poly = BRep_Tool::PolygonOnTriangulation(e, tri, loc);
                if (poly.IsNull()) continue;
                std::vector<int> nodes;
                for (int i = 1; i <= poly->NbNodes(); ++i) nodes.push_back(faceBase[fi] + poly->Node(i) - 1);
                if (sides.empty() || nodes != sides.back()) sides.push_back(std::move(nodes));
                if (!closed) break;
            }
        }
        for (std::size_t j = 1; j < sides.size(); ++j) {
            if (sides[j].size() != sides[0].size()) continue;
            for (std::size_t i = 0; i < sides[0].size(); ++i) {
                const int node = sides[j][i];
                Eigen::Vector3d& q = t.positions[node];
                const Eigen::Vector3d& p0 = t.positions[sides[0][i]];
                if (q == p0 || (q - p0).norm() > joinDistance) continue;
                q = p0;
                t.parameters[node] =
                    nearestParameters(model.patches[t.vertexPatch[node]].surface, t.parameters[node], p0);
            }
        }
    }
    snapShortEdges(t, kSmallCutEdge * (hi - lo).norm());
    dropCollapsed(t);
    return t;
}

Tessellation meshFaces(const CadShape& cs, const Model& model, double relativeDeflection) {
    try {
        return meshFacesSteps(cs, model, relativeDeflection);
    } catch (const Standard_Failure& f) {
        throw InvalidInput({Problem{-1, {}, "mesh", "faces Open CASCADE can mesh",
                                    std::string("Open CASCADE failed: ") + f.GetMessageString()}});
    }
}

}  // namespace

namespace {

/// The embedded knob's shape (throws Standard_Failure).
TopoDS_Shape revolvedPartShape() {
    // Profile in the xz plane (x = radius), closed along the axis.
    BRepBuilderAPI_MakePolygon profile;
    for (const auto& [r, z] : std::vector<std::pair<double, double>>{
             {0, 0}, {30, 0}, {30, 6}, {22, 12}, {22, 26}, {14, 32}, {0, 32}})
        profile.Add(gp_Pnt(r, 0.0, z));
    profile.Close();
    const TopoDS_Face face = BRepBuilderAPI_MakeFace(profile.Wire(), Standard_True).Face();
    TopoDS_Shape knob = BRepPrimAPI_MakeRevol(face, gp_Ax1(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), 2.0 * M_PI).Shape();
    // A fillet on the lower rim (the edge where the first cone meets the z = 6 circle... any
    // circular edge at radius 30 and z = 6).
    BRepFilletAPI_MakeFillet fillet(knob);
    for (TopExp_Explorer ex(knob, TopAbs_EDGE); ex.More(); ex.Next()) {
        const TopoDS_Edge& e = TopoDS::Edge(ex.Current());
        Bnd_Box b;
        BRepBndLib::Add(e, b);
        double x0, y0, z0, x1, y1, z1;
        b.Get(x0, y0, z0, x1, y1, z1);
        if (std::abs(z0 - 6.0) < 1e-6 && std::abs(z1 - 6.0) < 1e-6 && x1 - x0 > 50.0) fillet.Add(2.0, e);
    }
    if (fillet.NbContours() > 0) knob = fillet.Shape();
    // A slot across the top, and two cross holes through the shaft.
    const TopoDS_Shape slot = BRepPrimAPI_MakeBox(gp_Pnt(-40.0, -4.0, 26.0), 80.0, 8.0, 10.0).Shape();
    const TopoDS_Shape holeX = BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(-40.0, 0.0, 18.0), gp_Dir(1, 0, 0)), 4.0, 80.0).Shape();
    const TopoDS_Shape holeY = BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(0.0, -40.0, 18.0), gp_Dir(0, 1, 0)), 3.0, 80.0).Shape();
    TopoDS_Shape part = BRepAlgoAPI_Cut(knob, slot).Shape();
    part = BRepAlgoAPI_Cut(part, holeX).Shape();
    return BRepAlgoAPI_Cut(part, holeY).Shape();
}

}  // namespace

void writeCadRevolvedPart(const std::string& path) {
    writeBuilt(path, "the embedded revolved part", revolvedPartShape);
}

namespace {

/// The embedded closed-face model (throws Standard_Failure): solids side by side, not fused.
TopoDS_Shape closedFacesShape() {
    BRep_Builder b;
    TopoDS_Compound c;
    b.MakeCompound(c);
    b.Add(c, BRepPrimAPI_MakeSphere(gp_Pnt(0, 0, 0), 10.0).Shape());
    b.Add(c, BRepPrimAPI_MakeTorus(gp_Ax2(gp_Pnt(40, 0, 0), gp_Dir(0, 0, 1)), 12.0, 4.0).Shape());
    b.Add(c, BRepPrimAPI_MakeCone(gp_Ax2(gp_Pnt(80, 0, -8), gp_Dir(0, 0, 1)), 8.0, 0.0, 16.0).Shape());
    // A cylinder cut by a plane tilted 30 degrees about y: its side keeps an ellipse on top.
    const TopoDS_Shape cylinder = BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(110, 0, -10), gp_Dir(0, 0, 1)), 6.0, 24.0).Shape();
    gp_Trsf tilt;
    tilt.SetRotation(gp_Ax1(gp_Pnt(110, 0, 6), gp_Dir(0, 1, 0)), M_PI / 6.0);
    const TopoDS_Shape above = BRepBuilderAPI_Transform(
        BRepPrimAPI_MakeBox(gp_Pnt(90, -20, 6), 40.0, 40.0, 30.0).Shape(), tilt).Shape();
    b.Add(c, BRepAlgoAPI_Cut(cylinder, above).Shape());
    b.Add(c, BRepPrimAPI_MakeBox(gp_Pnt(130, -10, -10), 20.0, 20.0, 1e-4).Shape());  // 0.1 µm thick
    return c;
}

}  // namespace

void writeCadClosedFaces(const std::string& path) {
    writeBuilt(path, "the embedded closed-face model", closedFacesShape);
}

void detail::writeCadTorus(const std::string& path, int periodsU, int periodsV) {
    writeBuilt(path, "the torus face", [&]() -> TopoDS_Shape {
        Handle(Geom_ToroidalSurface) torus = new Geom_ToroidalSurface(gp_Ax3(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), 12.0, 4.0);
        const double u0 = 2.0 * M_PI * periodsU, v0 = 2.0 * M_PI * periodsV;
        return BRepBuilderAPI_MakeFace(torus, u0, u0 + 2.0 * M_PI, v0, v0 + 2.0 * M_PI, 1e-7).Face();
    });
}

void detail::writeCadSphereLune(const std::string& path, double degrees) {
    writeBuilt(path, "the sphere's lune", [&]() -> TopoDS_Shape {
        Handle(Geom_SphericalSurface) sphere = new Geom_SphericalSurface(gp_Ax3(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), 10.0);
        return BRepBuilderAPI_MakeFace(sphere, 0.0, degrees * M_PI / 180.0, -0.5 * M_PI, 0.5 * M_PI, 1e-7).Face();
    });
}

void detail::writeCadPartWithBrokenSeams(const std::string& path) {
    writeBuilt(path, "the embedded part with broken seams", []() -> TopoDS_Shape {
        BRep_Builder builder;
        TopoDS_Shape shape = BRepBuilderAPI_NurbsConvert(revolvedPartShape(), Standard_True).Shape();
        // What Open CASCADE 7.6's NURBS conversion did to trj3's periodic B-spline faces:
        // the second pcurve of each seam a line across the domain, not along the seam.
        // Each seam once: pieces of one cut cylinder share its surface, and so its pcurves.
        TopTools_MapOfShape done;
        for (TopExp_Explorer fx(shape, TopAbs_FACE); fx.More(); fx.Next()) {
            const TopoDS_Face face = TopoDS::Face(fx.Current());
            for (TopExp_Explorer ex(face, TopAbs_EDGE); ex.More(); ex.Next()) {
                const TopoDS_Edge edge = TopoDS::Edge(ex.Current());
                if (!BRep_Tool::IsClosed(edge, face) || BRep_Tool::Degenerated(edge) || !done.Add(edge)) continue;
                double a, b;
                const TopoDS_Edge fwd = TopoDS::Edge(edge.Oriented(TopAbs_FORWARD));
                Handle(Geom2d_Curve) good = BRep_Tool::CurveOnSurface(fwd, face, a, b);
                const gp_Pnt2d p0 = good->Value(a);
                Handle(Geom2d_Curve) broken = new Geom2d_TrimmedCurve(
                    new Geom2d_Line(p0, gp_Dir2d(1.0, 0.0)), a, b);
                builder.UpdateEdge(fwd, good, broken, face, BRep_Tool::Tolerance(edge));
            }
        }
        return shape;
    });
}

Tessellation tessellateCad(const CadImport& cad, double relativeDeflection) {
    if (!cad.shape) return {};
    return meshFaces(*static_cast<const CadShape*>(cad.shape.get()), cad.model, relativeDeflection);
}

std::string cadShapeBrep(const CadImport& cad) {
    if (!cad.shape) return {};
    const CadShape& cs = *static_cast<const CadShape*>(cad.shape.get());
    TopoDS_Compound c;
    BRep_Builder b;
    b.MakeCompound(c);
    for (const TopoDS_Face& f : cs.faces) b.Add(c, f);
    std::ostringstream out;
    BRepTools::Write(c, out);
    return out.str();
}

Tessellation tessellateBrep(const std::string& brep, const Model& model, double relativeDeflection) {
    CaptureMessages messages;
    CadShape cs;
    try {
        std::istringstream in(brep);
        BRep_Builder b;
        BRepTools::Read(cs.shape, in, b);
    } catch (const Standard_Failure& f) {
        cs.shape.Nullify();
    }
    if (cs.shape.IsNull())
        throw InvalidInput({Problem{-1, {}, "brep", "a shape written by cadShapeBrep()", readError(messages)}});
    TopTools_IndexedMapOfShape faces;
    TopExp::MapShapes(cs.shape, TopAbs_FACE, faces);
    for (int fi = 1; fi <= faces.Extent(); ++fi) cs.faces.push_back(TopoDS::Face(faces(fi)));
    return meshFaces(cs, model, relativeDeflection);
}

}  // namespace nurbs_atlas
