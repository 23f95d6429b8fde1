// Disjoint sets of 0..n-1 (union–find): every set is represented by its smallest member, so that labels
// derived from the representatives do not depend on the order of the unions.  Pure C++.
#pragma once
#include <algorithm>
#include <numeric>
#include <vector>

namespace bcm {

class DisjointSets {
public:
	explicit DisjointSets(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
	int find(int i)
	{
		while (parent[i] != i) i = parent[i] = parent[parent[i]]; // path halving
		return i;
	}
	void unite(int a, int b)
	{
		a = find(a);
		b = find(b);
		if (a != b) parent[std::max(a, b)] = std::min(a, b);
	}

private:
	std::vector<int> parent;
};

} // namespace bcm
