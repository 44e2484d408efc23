#pragma once
/// Mass properties of one belt element: one pitch of belt (land + body) and its tooth.
///
/// Section in the element frame: x along the pitch (cord) line, y normal to it, positive
/// towards the teeth. The body spans y in [-pitch_line_to_back, PLD] over the whole pitch;
/// the parabolic tooth stands on the land (y = PLD) with root width b and height h, its
/// half-width at height u above the land being (b/2) sqrt(1 - u/h). Tooth area (2/3) b h,
/// centroid 2h/5 above the land; second moments in closed form. The material density is
/// chosen so that the element mass over one pitch equals mass_per_length (one density
/// for cord, rubber and facing: the composite is not resolved).

#include "beltcore/spec/model_spec.hpp"

namespace beltcore {

/// Mass properties of one belt element (SI).
struct ToothSection {
  double area_m2 = 0.0;            ///< section area of one element (body + tooth), m^2
  double body_thickness_m = 0.0;   ///< back to land, m
  double density_kg_per_m3 = 0.0;  ///< implied by mass_per_length, kg/m^3
  double mass_kg = 0.0;            ///< element mass, kg
  double centroid_offset_m = 0.0;  ///< centroid above the pitch line (towards teeth), m
  double inertia_kg_m2 = 0.0;      ///< about the centroid, out of the plane, kg m^2
};

/// Computes the element's mass properties. Precondition: validate(spec) passed.
ToothSection tooth_section(const BeltSpec& belt);

/// One rigid link of the belt chain: the part of a pitch that one body carries, in its own
/// frame (x along the cord from the link's middle, y towards the teeth), SI.
struct LinkSection {
  double length_m = 0.0;           ///< along the cord, unstretched, m
  double mass_kg = 0.0;            ///< kg
  double centroid_offset_m = 0.0;  ///< centroid above the pitch line (towards teeth), m
  double inertia_kg_m2 = 0.0;      ///< about the centroid, out of the plane, kg m^2
  bool tooth = false;              ///< carries the tooth
};

/// The links of one pitch, in the running direction, with the element's density (the
/// same mass per pitch). The paper's model (BeltModelKind::kPaper): one link, the element
/// (tooth_section). The land resolved (kLand): the tooth with the belt body over its root
/// width b, then land_segments equal lengths (p - b) / land_segments of the body alone.
/// Precondition: validate(spec) passed.
std::vector<LinkSection> link_sections(const BeltSpec& belt);

}  // namespace beltcore
