// Python bindings of the pure geometry (no YADE types): sequences of 3-sequences in, lists and dicts out.
#include "GeometryBindings.hpp"
#include "geometry/Tessellation.hpp"
#include "geometry/MassProperties.hpp"
#include "geometry/SharedFaces.hpp"
#include "geometry/YadeShape.hpp"
#include <boost/python.hpp>
#include <cmath>
#include <stdexcept>
#include <string>

namespace py = boost::python;
using bcm::geometry::Vec3;

namespace bcm {
namespace python {

	namespace {
		std::vector<Vec3> toPoints(const py::object& seq, const std::string& arg)
		{
			std::vector<Vec3> out;
			const long        n = py::len(seq);
			out.reserve(n);
			for (long i = 0; i < n; ++i) {
				py::object item = seq[i];
				if (py::len(item) != 3) throw std::invalid_argument(arg + "[" + std::to_string(i) + "] must have 3 coordinates");
				Vec3 v;
				for (int k = 0; k < 3; ++k) {
					py::extract<double> x(item[k]);
					if (!x.check()) throw std::invalid_argument(arg + "[" + std::to_string(i) + "] has a non-numeric coordinate");
					v[k] = x();
				}
				out.push_back(v);
			}
			return out;
		}

		py::tuple toTuple(const Vec3& v) { return py::make_tuple(v[0], v[1], v[2]); }

		py::list toList(const std::vector<Vec3>& pts)
		{
			py::list l;
			for (const Vec3& p : pts) l.append(toTuple(p));
			return l;
		}

		py::list toList(const std::vector<int>& ints)
		{
			py::list l;
			for (int i : ints) l.append(i);
			return l;
		}

		py::dict toDict(const geometry::Tessellation& t)
		{
			py::list cells;
			for (const auto& c : t.cells) {
				py::dict d;
				d["vertices"] = toList(c.vertices);
				py::list faces;
				for (const auto& f : c.faces) faces.append(toList(f));
				d["faces"]      = faces;
				d["neighbours"] = toList(c.faceNeighbour);
				d["volume"]     = c.volume;
				d["centroid"]   = toTuple(c.centroid);
				cells.append(d);
			}
			py::list interfaces;
			for (const auto& i : t.interfaces) {
				py::dict d;
				d["cells"]    = py::make_tuple(i.cellA, i.cellB);
				d["polygon"]  = toList(i.polygon);
				d["normal"]   = toTuple(i.normal);
				d["centroid"] = toTuple(i.centroid);
				d["area"]     = i.area;
				interfaces.append(d);
			}
			py::dict out;
			out["cells"]              = cells;
			out["interfaces"]         = interfaces;
			out["hull_volume"]        = t.hullVolume;
			out["tiny_faces_dropped"] = t.tinyFacesDropped;
			return out;
		}

		py::dict tessellate(const py::object& seeds, const py::object& hullPoints, const py::object& halfSpaces, double tinyFaceTolerance)
		{
			const bool havePoints = !hullPoints.is_none(), haveHalfSpaces = !halfSpaces.is_none();
			if (havePoints == haveHalfSpaces) throw std::invalid_argument("give exactly one of hull_points and half_spaces");
			const std::vector<Vec3> s = toPoints(seeds, "seeds");
			if (havePoints) return toDict(geometry::tessellateConvexHull(s, toPoints(hullPoints, "hull_points"), tinyFaceTolerance));
			std::vector<geometry::HalfSpace> h;
			const long                       n = py::len(halfSpaces);
			for (long k = 0; k < n; ++k) {
				py::object hs = halfSpaces[k];
				if (py::len(hs) != 2) throw std::invalid_argument("half_spaces[" + std::to_string(k) + "] must be (normal, offset)");
				py::extract<double> offset(hs[1]);
				if (!offset.check()) throw std::invalid_argument("half_spaces[" + std::to_string(k) + "]: offset is not a number");
				h.push_back(geometry::HalfSpace { toPoints(py::make_tuple(hs[0]), "half_spaces[" + std::to_string(k) + "].normal")[0], offset() });
			}
			return toDict(geometry::tessellateHalfSpaces(s, h, tinyFaceTolerance));
		}

		py::dict sharedFaces(const py::object& cells, double tolerance, double angleTolerance, double minArea)
		{
			if (!(tolerance >= 0) || !std::isfinite(tolerance)) throw std::invalid_argument("tolerance must be a finite number >= 0");
			if (!(angleTolerance >= 0 && angleTolerance < 0.1)) throw std::invalid_argument("angle_tolerance must lie in [0, 0.1) rad");
			geometry::Tessellation t;
			const long             n = py::len(cells);
			if (n < 1) throw std::invalid_argument("cells: at least one cell is needed");
			for (long i = 0; i < n; ++i)
				t.cells.push_back(geometry::convexCell(toPoints(cells[i], "cells[" + std::to_string(i) + "]"), tolerance, int(i)));
			t.interfaces = geometry::sharedFaces(t.cells, tolerance, angleTolerance, minArea);
			t.hullVolume = 0;
			for (const auto& c : t.cells) t.hullVolume += c.volume;
			t.tinyFacesDropped = 0;
			// neighbour across each face, where a face became (part of) an interface
			for (const auto& itf : t.interfaces)
				for (int side = 0; side < 2; ++side) {
					auto&      c     = t.cells[side ? itf.cellB : itf.cellA];
					const Vec3 n     = side ? Vec3(-itf.normal) : itf.normal;
					for (size_t f = 0; f < c.faces.size(); ++f) {
						std::vector<Vec3> poly;
						for (int v : c.faces[f]) poly.push_back(c.vertices[v]);
						if (geometry::polygonAreaVector(poly).normalized().dot(n) > 1 - 1e-6) c.faceNeighbour[f] = side ? itf.cellA : itf.cellB;
					}
				}
			return toDict(t);
		}

		py::list convexHullHalfSpaces(const py::object& points)
		{
			py::list out;
			for (const auto& h : geometry::convexHullHalfSpaces(toPoints(points, "points"))) out.append(py::make_tuple(toTuple(h.normal), h.offset));
			return out;
		}
	}

	void exportGeometry()
	{
		py::def("mass_properties",
		        +[](const py::object& vertices, const py::object& faces) {
			        std::vector<std::vector<int>> f;
			        for (long k = 0; k < py::len(faces); ++k) {
				        std::vector<int> face;
				        for (long j = 0; j < py::len(faces[k]); ++j) face.push_back(py::extract<int>(faces[k][j]));
				        f.push_back(face);
			        }
			        const auto mp = geometry::massProperties(toPoints(vertices, "vertices"), f);
			        py::dict   d;
			        d["volume"]            = mp.volume;
			        d["centroid"]          = toTuple(mp.centroid);
			        d["principal_moments"] = toTuple(mp.principalMoments);
			        d["orientation"]       = py::make_tuple(mp.orientation.w(), mp.orientation.x(), mp.orientation.y(), mp.orientation.z());
			        d["local_vertices"]    = toList(mp.localVertices);
			        return d;
		        },
		        (py::arg("vertices"), py::arg("faces")),
		        "Volume, centroid, principal moments of unit density (ascending), orientation (w, x, y, z: principal "
		        "frame to world) and vertices in the principal frame of a convex cell with faces counter-clockwise seen "
		        "from outside. Deterministic to the last bit.");
		py::def("yade_stable_vertices",
		        +[](const py::object& points) { return toList(geometry::yadeStableVertices(toPoints(points, "points"))); },
		        py::arg("points"),
		        "The vertices (in input order) that YADE's Polyhedra keeps: hull vertices that its facet simplification "
		        "does not delete. Give Polyhedra(v=...) only such lists.");
		py::def("tessellate",
		        &tessellate,
		        (py::arg("seeds"), py::arg("hull_points") = py::object(), py::arg("half_spaces") = py::object(), py::arg("tiny_face_tolerance") = 1e-9),
		        "Exact Voronoi cells of `seeds` clipped by the convex hull of `hull_points` or by `half_spaces` "
		        "[(normal, offset), ...] meaning normal·x <= offset. Returns a dict with 'cells' (vertices, faces "
		        "counter-clockwise seen from outside, neighbour across each face or -1, volume, centroid), 'interfaces' "
		        "(cells (a, b) with a < b, polygon, unit normal from a to b, centroid, area), 'hull_volume' and "
		        "'tiny_faces_dropped'. Shared faces with area <= tiny_face_tolerance·(V/N)^(2/3) are not interfaces.");
		py::def("shared_faces",
		        &sharedFaces,
		        (py::arg("cells"), py::arg("tolerance"), py::arg("angle_tolerance") = 1e-6, py::arg("min_area") = 0.),
		        "Convex cells from vertex lists and the faces they share. `cells` is a list of vertex lists; faces are "
		        "coplanar when their planes are within `tolerance` [m] and their normals opposite within "
		        "`angle_tolerance` [rad]; an interface is the overlap of the two faces, kept if its area > min_area. "
		        "Returns the same dict as tessellate() (hull_volume = total cell volume). Raises ValueError naming the "
		        "cell that is flat or not convex.");
		py::def("convex_hull_half_spaces",
		        &convexHullHalfSpaces,
		        py::arg("points"),
		        "Half-spaces [(normal, offset), ...] (normal·x <= offset) of the convex hull of `points`, one per face plane.");
	}

} // namespace python
} // namespace bcm
