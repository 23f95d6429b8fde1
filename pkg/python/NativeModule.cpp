// bcm._bcm_native: the C++ half of the `bcm` Python package.
#include "GeometryBindings.hpp"
#include "SceneBindings.hpp"
#include <boost/python.hpp>

BOOST_PYTHON_MODULE(_bcm_native)
{
	boost::python::scope().attr("__doc__") = "Native part of yade-bcm's Python package: exact tessellation and scene helpers.";
	bcm::python::exportGeometry();
	bcm::python::exportScene();
}
