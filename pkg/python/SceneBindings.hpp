#pragma once
namespace bcm {
namespace python {
	void exportScene(); // registers the scene helpers (need a running YADE) in the current Python module
}
}
