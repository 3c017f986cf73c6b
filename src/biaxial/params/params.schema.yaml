# Every run parameter of biaxial: type, range, default, unit and meaning.
# One flat, dotted namespace shared by config files, --set KEY=VALUE, netCDF attributes
# and the experiment database. Defaults are the paper's Table 1 and documented choices for
# what the paper leaves open. This file is the single source of truth for defaults.
$schema: "https://json-schema.org/draft/2020-12/schema"
title: biaxial run parameters
type: object
additionalProperties: false
properties:
  n_particles:
    type: integer
    minimum: 2
    maximum: 200000
    default: 1000
    description: "number of discs (paper: 1000)"
  r_min:
    type: number
    exclusiveMinimum: 0
    default: 3.7e-3
    description: "smallest disc radius, m (paper: 3.7e-3)"
  r_max:
    type: number
    exclusiveMinimum: 0
    default: 7.4e-3
    description: "largest disc radius, m; radii uniform in [r_min, r_max] (paper: 7.4e-3)"
  density:
    type: number
    exclusiveMinimum: 0
    default: 20.0
    description: "areal particle density rho, kg/m^2; mass = rho*pi*r^2 (Table 1)"
  k:
    type: number
    exclusiveMinimum: 0
    default: 10000.0
    description: "normal contact stiffness, N/m (Table 1, eq. 5)"
  gamma_p:
    type: number
    minimum: 0
    default: 0.2938
    description: "normal contact damping, N s/m, not scaled by mass (Table 1, eq. 5); e = 0.8 for the smallest pair"
  gamma_b:
    type: number
    minimum: 0
    default: 0.0294
    description: "background damping on the peculiar velocity, N s/m (Table 1, eq. 2)"
  gamma_w:
    type: number
    minimum: 0
    default: 10.0
    description: "wall damping of the stress-controlled preparation, N s/m (Table 1, eqs. 7-8)"
  p0:
    type: number
    exclusiveMinimum: 0
    default: 100.0
    description: "target isotropic pressure of the preparation, N/m (Table 1)"
  wall_mass:
    type: number
    exclusiveMinimum: 0
    default: 0.01
    description: "wall mass m_w of the stress-controlled preparation, kg (eqs. 7-8; not given in the paper)"
  dt_fraction:
    type: number
    exclusiveMinimum: 0
    maximum: 1
    default: 0.02
    description: "time step as a fraction of the contact time t_c = pi/sqrt(2k/m_min) of the smallest pair (paper: 1/50, eq. 6)"
  verlet_skin:
    type: number
    exclusiveMinimum: 0
    maximum: 5
    default: 0.3
    description: "Verlet-list skin in units of r_min (numerical setting; results do not depend on it)"
  n_samples:
    type: integer
    minimum: 2
    maximum: 1000000
    default: 201
    description: "number of measurement points along a ramp, equally spaced in time, both ends included"
  isotropic.strain:
    type: number
    exclusiveMinimum: 0
    maximum: 0.5
    default: 0.01
    description: "final volumetric strain eps_v of the isotropic compression (compression positive)"
  isotropic.duration:
    type: number
    exclusiveMinimum: 0
    default: 0.32
    description: "duration T of the isotropic half-cosine ramp, s (peak inertial number 2.5e-4 at the defaults)"
  shear.strain:
    type: number
    exclusiveMinimum: 0
    maximum: 0.5
    default: 0.1
    description: "final deviatoric strain gamma of the pure shear (x compressed, y extended)"
  shear.duration:
    type: number
    exclusiveMinimum: 0
    default: 1.6
    description: "duration T of the pure-shear half-cosine ramp, s (peak inertial number 4.9e-4 at the defaults)"
  reversal.strain:
    type: number
    exclusiveMinimum: 0
    maximum: 0.5
    default: 0.1
    description: "turning gamma of the reversal path: pure shear 0 -> +strain -> -strain (x compressed first)"
  reversal.duration:
    type: number
    exclusiveMinimum: 0
    default: 1.6
    description: "duration of the reversal's half-cosine to +strain, s; the return to -strain takes twice as long at the same peak rate (peak inertial number 4.9e-4 at the defaults, the shear ramp's)"
  cyclic.amplitude:
    type: number
    exclusiveMinimum: 0
    maximum: 0.5
    default: 0.02
    description: "gamma amplitude of the cyclic path's pure-shear cycles 0 -> +a -> 0 -> -a -> 0"
  cyclic.cycles:
    type: integer
    minimum: 1
    maximum: 1000
    default: 5
    description: "number of cycles of the cyclic path"
  cyclic.duration:
    type: number
    exclusiveMinimum: 0
    default: 1.28
    description: "duration of one cycle, s: half-cosines of a quarter cycle from 0 to +-a and of half a cycle from +-a to -+a (peak inertial number 4.9e-4 at the defaults, the shear ramp's)"
  biaxial.strain:
    type: number
    exclusiveMinimum: 0
    maximum: 0.5
    default: 0.1
    description: "final eps_xx of the biaxial path (x compressed along a half-cosine, the y wall holding biaxial.stress_ratio p0)"
  biaxial.duration:
    type: number
    exclusiveMinimum: 0
    default: 1.6
    description: "duration of the biaxial path's half-cosine in eps_xx, s (peak inertial number 4.9e-4 at the defaults, the shear ramp's)"
  biaxial.stress_ratio:
    type: number
    exclusiveMinimum: 0
    default: 1.0
    description: "sigma_yy held by the y wall in the biaxial path, in units of p0 (eqs. 7-8 on that axis alone, hold.wall_mass and hold.gamma_w; dimensionless)"
  hold.wall_mass:
    type: number
    exclusiveMinimum: 0
    default: 0.001
    description: "mass of the wall of an axis that holds a stress in a dynamic path (eqs. 7-8), kg: light enough for the box mode sqrt(C2222/m) to stay below the contact frequency pi/t_c, so any stable time step is stable for it (the figures: docs/engine.md, Dynamic hold)"
  hold.gamma_w:
    type: number
    minimum: 0
    default: 3.0
    description: "damping of that wall, N s/m: a damping ratio about that of the preparation's walls; the held stress lags its target by about gamma_w times the strain rate (measured: docs/engine.md, Dynamic hold)"
  custom.segments:
    type: string
    default: ""
    description: "segments of the custom path, in order, as a YAML/JSON list (stored as canonical JSON): each {duration (s), eps_xx, eps_yy (strain increments along a half-cosine, default 0), sigma_xx or sigma_yy (N/m: that axis's wall holds this stress instead of ramping)}; empty: no custom path"
  loading:
    type: string
    enum: [dynamic, quasistatic]
    default: dynamic
    description: "how a protocol loads the packing: dynamic (half-cosine ramps of eq. 2 in time) or quasistatic (affine strain increments, each followed by an energy minimisation at fixed box: the rate-free limit)"
  quasistatic.strain_step:
    type: number
    exclusiveMinimum: 0
    default: 2.0e-4
    description: "largest affine increment of the driving strain between two energy minimisations (loading: quasistatic); where a sample interval is smaller, that interval is one increment"
  quasistatic.force_tol:
    type: number
    exclusiveMinimum: 0
    default: 1.0e-5
    description: "an energy minimisation has converged when the largest net force on a disc with three or more contacts is below this times the mean contact force (dimensionless)"
  quasistatic.between_samples_factor:
    type: number
    minimum: 1
    default: 1.0
    description: "the minimisations of the increments that end between two samples (states that are not measured) stop at this times quasistatic.force_tol; those that end at a sample at quasistatic.force_tol itself"
  quasistatic.max_iterations:
    type: integer
    minimum: 1
    maximum: 1000000
    default: 100000
    description: "FIRE iterations allowed for one minimisation before it fails"
  quasistatic.dt_max:
    type: number
    exclusiveMinimum: 0
    maximum: 2
    default: 0.2
    description: "largest FIRE time step as a fraction of the contact time t_c (0.2 = 10 time steps of the dynamic method at dt_fraction 1/50); discs all carry the smallest disc's mass"
  quasistatic.fire_alpha0:
    type: number
    exclusiveMinimum: 0
    exclusiveMaximum: 1
    default: 0.25
    description: "FIRE's mixing of the velocity toward the force, set at each uphill step and shrunk by 0.99 at each step after the delay (Guenole et al. 2020's published 0.25)"
  quasistatic.fire_delay:
    type: integer
    minimum: 0
    maximum: 1000
    default: 20
    description: "FIRE's downhill steps in a row before its time step grows and its mixing shrinks, and its first steps without a half step back (Guenole et al. 2020's published 20)"
  prepare.method:
    type: string
    enum: [walls, minimise]
    default: walls
    description: "walls: stress-controlled walls of eqs. 7-8 (the paper); minimise: energy minimisations at fixed box with box updates toward p0 and zero shear stress (enthalpy U + p0 Lx Ly, FIRE settings from quasistatic.*)"
  prepare.dt_fraction:
    type: number
    exclusiveMinimum: 0
    maximum: 1
    default: 0.02
    description: "time step of the wall preparation as a fraction of t_c (dt_fraction is the ramps' step, so ramps at another step share the packings)"
  prepare.packing_fraction:
    type: number
    exclusiveMinimum: 0
    maximum: 0.5
    default: 0.3
    description: "area fraction of the dilute random start of the preparation"
  prepare.pressure_tol:
    type: number
    exclusiveMinimum: 0
    default: 1.0e-3
    description: "preparation stops when |p - p0|/p0 is below this ..."
  prepare.shear_tol:
    type: number
    exclusiveMinimum: 0
    default: 1.0e-3
    description: "... and |tau|/p is below this ..."
  prepare.kinetic_tol:
    type: number
    exclusiveMinimum: 0
    default: 1.0e-8
    description: "... and the kinetic energy per particle over p0*r_mean^2 is below this"
  prepare.check_interval:
    type: number
    exclusiveMinimum: 0
    default: 0.005
    description: "time between two checks of the stop criteria, s"
  prepare.max_time:
    type: number
    exclusiveMinimum: 0
    default: 30.0
    description: "simulated time after which a preparation that has not met its criteria fails, s"
