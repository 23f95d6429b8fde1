#include "MassProperties.hpp"
#include <Eigen/Eigenvalues>
#include <stdexcept>

namespace bcm {
namespace geometry {

	MassProperties massProperties(const std::vector<Vec3>& vertices, const std::vector<std::vector<int>>& faces)
	{
		MassProperties mp;
		polyhedronVolumeAndCentroid(vertices, faces, mp.volume, mp.centroid);
		if (!(mp.volume > 0)) throw std::invalid_argument("a cell has no volume");
		// inertia about the centroid from tetrahedra (centroid, face fan): ∫ x xᵀ over a tetrahedron with
		// one vertex at the origin and edges a, b, c is det/120 · (Σ a aᵀ... + (a+b+c)(a+b+c)ᵀ)
		Eigen::Matrix3d C = Eigen::Matrix3d::Zero(); // covariance ∫ x xᵀ dV
		for (const auto& f : faces)
			for (size_t k = 1; k + 1 < f.size(); ++k) {
				const Vec3   a = vertices[f[0]] - mp.centroid, b = vertices[f[k]] - mp.centroid, c = vertices[f[k + 1]] - mp.centroid;
				const double d = a.dot(b.cross(c));
				const Vec3   s = a + b + c;
				C += d / 120 * (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
			}
		const Eigen::Matrix3d I = Eigen::Matrix3d::Identity() * C.trace() - C;
		Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(I);
		Eigen::Matrix3d                                Q = eig.eigenvectors();
		// a canonical frame: each axis's largest component positive, right-handed
		for (int k = 0; k < 2; ++k) {
			Eigen::Index i;
			Q.col(k).cwiseAbs().maxCoeff(&i);
			if (Q(i, k) < 0) Q.col(k) = -Q.col(k);
		}
		Q.col(2)            = Q.col(0).cross(Q.col(1));
		mp.principalMoments = eig.eigenvalues();
		mp.orientation      = Eigen::Quaterniond(Q).normalized();
		const Eigen::Matrix3d R = mp.orientation.toRotationMatrix();
		for (const Vec3& v : vertices) mp.localVertices.push_back(R.transpose() * (v - mp.centroid));
		return mp;
	}

} // namespace geometry
} // namespace bcm
