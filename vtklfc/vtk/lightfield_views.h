// Helpers around a light-field rendering that the command line, the measurements and the
// tests share: views placed between light-field cameras (a Voronoi vertex of the camera
// layout on U, the point farthest from its nearest cameras), partial residency of a page
// store (a random fraction of the stored pages, seeded), and the two diagnostic maps of a
// light-field frame: the source-colour map (DESIGN.md: grey full light field, blue
// fallback) and the per-pixel missing ray contribution. No VTK: pure lfc_core types.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

#include "vtklfc/core/image.h"
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/lightfield/page_store.h"
#include "vtklfc/core/lightfield/ray_sampling_cpu.h"
#include "vtklfc/core/view.h"

namespace lfc::scene {

/// A point of U between cameras: the vertex of the cameras' Voronoi diagram on U (a point
/// equidistant from three cameras with no camera closer) nearest to `near`, which is first
/// moved onto U along the line from C (sphere) or perpendicular to the plane. Found from the
/// circumcentres of triples of the cameras nearest to `near`; `distance`, when given,
/// receives the distance to the nearest camera. Throws lfc::Error for fewer than 3 cameras.
glm::dvec3 point_between_cameras(const LightField& lf, const glm::dvec3& near,
                                 double* distance = nullptr);

/// The orbit view (ViewParams: azimuth, elevation, distance) whose eye is at `eye`, looking
/// at the volume centre; fov, focus and aperture are taken from `base`, and so is the
/// azimuth within 1e-5 rad of the poles (where it only turns the image).
ViewParams view_from_eye(const LightField& lf, const glm::dvec3& eye, const ViewParams& base = {});

/// A page table over `store` in which only `fraction` (0..1) of the stored pages are
/// resident, chosen at random with `seed`; EMPTY pages stay resident (they need no slot),
/// missing ones stay missing. Returns the table (PageIndex -> slot, kNotResident,
/// kEmptyPage); view it with PageTableView{table.data(), store.slot_data().data(), P}.
std::vector<std::int32_t> resident_subset(const PageStore& store, double fraction,
                                          std::uint32_t seed);

/// Source-colour map of a light-field frame: grey where every ray read a resident
/// full-resolution page, blue where some ray read the fallback light field, black where a
/// ray had no page at all (no fallback). Shaded by the frame's alpha (30 % where it is
/// transparent, full colour where opaque) so that the volume's shape stays visible.
ImageRGBA8 sources_map(const LightFieldFrame& frame);

/// Per-pixel missing ray contribution (LightFieldFrame::missing, 0..1) as grey 0..255.
ImageGray8 missing_map(const LightFieldFrame& frame);

}  // namespace lfc::scene
