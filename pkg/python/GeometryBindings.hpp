#pragma once
namespace bcm {
namespace python {
	void exportGeometry(); // registers the geometry functions in the current Python module
}
}
