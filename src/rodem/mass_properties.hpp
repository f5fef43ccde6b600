// SPDX-License-Identifier: MIT
// Mass and principal inertia of a rod from the exact union of its spheres or the sum (docs/model.md).
#pragma once
#include "rodem/rod_shape.hpp"

namespace rodem {

enum class MassModel { union_, sum };

/// Mass [kg] and principal moments [kg m^2] about the centre of mass. In 3D, perp is about any
/// transverse axis and axial about the rod axis; in 2D, perp is the polar moment (about the
/// out-of-plane axis) and axial is 0.
struct MassProperties {
    double mass = 0.0;
    double inertia_perp = 0.0;
    double inertia_axial = 0.0;
    double volume = 0.0;  ///< 3D volume [m^3]; 2D area times thickness
};

/// Rod of spheres (3D) with density rho [kg/m^3].
MassProperties rod_mass_properties_3d(const RodShape& shape, double rho, MassModel model);
/// Rod of disks (2D) of out-of-plane thickness t [m].
MassProperties rod_mass_properties_2d(const RodShape& shape, double rho, double t, MassModel model);
/// Exact capsule (spherocylinder) of diameter d and core length L (3D).
MassProperties capsule_mass_properties_3d(double d, double L, double rho);
/// Exact stadium (2D capsule) of diameter d and core length L, thickness t.
MassProperties capsule_mass_properties_2d(double d, double L, double rho, double t);

/// The mass properties of a body of the dimension's kind: density rho [kg/m^3], 2D thickness t [m]
/// (unused in 3D).
template <int Dim>
struct ShapeMass;
template <>
struct ShapeMass<3> {
    static MassProperties rod(const RodShape& s, double rho, double, MassModel m) { return rod_mass_properties_3d(s, rho, m); }
    static MassProperties capsule(double d, double L, double rho, double) { return capsule_mass_properties_3d(d, L, rho); }
};
template <>
struct ShapeMass<2> {
    static MassProperties rod(const RodShape& s, double rho, double t, MassModel m) {
        return rod_mass_properties_2d(s, rho, t, m);
    }
    static MassProperties capsule(double d, double L, double rho, double t) {
        return capsule_mass_properties_2d(d, L, rho, t);
    }
};

template <int Dim>
MassProperties rod_mass_properties(const RodShape& shape, double rho, double t, MassModel model) {
    return ShapeMass<Dim>::rod(shape, rho, t, model);
}

}  // namespace rodem
