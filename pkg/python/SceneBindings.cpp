// Scene helpers that YADE's Python API lacks: inserting an interaction whose geometry and physics are
// already known (a cohesive interface from the tessellation), without running any dispatcher.
#include "SceneBindings.hpp"
#include <core/Interaction.hpp>
#include <core/InteractionContainer.hpp>
#include <core/Omega.hpp>
#include <core/Scene.hpp>
#include <boost/python.hpp>
#include <stdexcept>
#include <string>

namespace py = boost::python;

namespace bcm {
namespace python {

	namespace {
		void insertInteraction(yade::Body::id_t id1, yade::Body::id_t id2, const yade::shared_ptr<yade::IGeom>& geom, const yade::shared_ptr<yade::IPhys>& phys)
		{
			const yade::shared_ptr<yade::Scene>& scene = yade::Omega::instance().getScene();
			const auto                           n     = yade::Body::id_t(scene->bodies->size());
			for (auto id : { id1, id2 })
				if (id < 0 || id >= n || !(*scene->bodies)[id])
					throw std::invalid_argument("insert_interaction: no body with id " + std::to_string(id));
			if (id1 == id2) throw std::invalid_argument("insert_interaction: id1 and id2 must differ");
			if (!geom || !phys) throw std::invalid_argument("insert_interaction: geom and phys must both be given");
			if (scene->interactions->found(id1, id2))
				throw std::invalid_argument("insert_interaction: bodies " + std::to_string(id1) + " and " + std::to_string(id2) + " already interact");
			auto I          = yade::shared_ptr<yade::Interaction>(new yade::Interaction(id1, id2));
			I->geom         = geom;
			I->phys         = phys;
			I->iterMadeReal = scene->iter;
			scene->interactions->insert(I);
		}
	}

	void exportScene()
	{
		py::def("insert_interaction",
		        &insertInteraction,
		        (py::arg("id1"), py::arg("id2"), py::arg("geom"), py::arg("phys")),
		        "Insert a real interaction between bodies id1 and id2 of the current scene with the given geometry and "
		        "physics (no dispatcher runs). Raises ValueError if a body is missing or the pair already interacts.");
	}

} // namespace python
} // namespace bcm
