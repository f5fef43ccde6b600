// SPDX-License-Identifier: MIT
// RodShape: N equal spheres (3D) / disks (2D) of diameter d on a line, spaced s apart (SPEC §1).
#pragma once

namespace rodem {

struct RodShape {
    int N = 1;       ///< spheres per rod
    double d = 0.0;  ///< sphere diameter [m]
    double s = 0.0;  ///< centre spacing [m]; s = d is the bumpy rigid bar, s < d superposed

    double r() const { return 0.5 * d; }
    double alpha() const { return 1.0 - s / d; }  ///< overlap ratio
    double L() const { return (N - 1) * s; }      ///< distance between the end sphere centres [m]
    /// Position of sphere k along the axis, measured from the centre of mass [m].
    double offset(int k) const { return (k - 0.5 * (N - 1)) * s; }
};

}  // namespace rodem
