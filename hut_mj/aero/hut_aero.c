// hut.aero: fixed-wing aerodynamics as a MuJoCo passive-force engine plugin.
//
// One plugin instance per aircraft body:
//
//   <extension> <plugin plugin="hut.aero">
//     <instance name="aero"> <config key="S" value="0.55"/> ... </instance>
//   </plugin> </extension>
//   <worldbody> <body name="uav_z"> <freejoint/> ... <plugin instance="aero"/> </body>
//
// (A named instance, rather than config inside the body's <plugin>, survives MjSpec.attach,
// which is how hut_mj builds multi-aircraft scenes.)
//
// Equations: Beard & McLain, "Small Unmanned Aircraft" (2012), ch. 4, with the choices documented
// in docs/aerodynamics.md. hut_mj/aero/reference.py implements the same equations in NumPy; the
// tests hold the two equal to 1e-9 relative.
//
// Frames. MuJoCo bodies here are x forward, y left, z up (FLU). The coefficients are published in
// the aeronautical body frame x forward, y right, z down (FRD), so the state is mirrored into FRD
// (flip y and z), forces and moments are computed there exactly as in the book, and mirrored back.
// Control surfaces keep the book's sign conventions: +elevator is trailing edge down (nose down),
// +aileron gives a positive (right wing down) rolling moment when Cl_delta_a > 0, +rudder gives
// the yawing moment Cn_delta_r * delta_r in FRD.
//
// Air. The air-relative velocity is the velocity of the aircraft's centre of mass minus the
// model's wind (mjModel.opt.wind, world frame) minus an optional turbulence gust (body frame): a
// first-order Gauss-Markov process per body axis with intensity turbulence_sigma and length scale
// turbulence_length, drawn from a counter-based generator whose seed and counter live in
// plugin_state, so that a saved and restored state (and mujoco.batch.Batch) replays it exactly.
//
// Errors. A missing, malformed, non-finite or out-of-range config value, or an unknown actuator,
// raises mju_error naming the body and the key. A non-finite air-relative state raises mju_error
// naming the aircraft.

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <mujoco/mujoco.h>

// ------------------------------------------------------------------------ configuration keys

// X-macro: key, rule. Rules: 'p' > 0, 'n' >= 0, 'f' any finite value, 'o' optional (>= 0).
#define HUT_AERO_KEYS(X)                                                                        \
  X(S, 'p') X(b, 'p') X(c, 'p') X(rho, 'p')                                                     \
  X(S_prop, 'n') X(C_prop, 'n') X(k_motor, 'n')                                                 \
  X(CL0, 'f') X(CLalpha, 'f') X(CLq, 'f') X(CLdelta_e, 'f') X(M, 'p') X(alpha0, 'p')            \
  X(CDp, 'n') X(e, 'p') X(CDq, 'f') X(CDdelta_e, 'n')                                           \
  X(Cm0, 'f') X(Cmalpha, 'f') X(Cmq, 'f') X(Cmdelta_e, 'f')                                     \
  X(CY0, 'f') X(CYbeta, 'f') X(CYp, 'f') X(CYr, 'f') X(CYdelta_a, 'f') X(CYdelta_r, 'f')        \
  X(Cl0, 'f') X(Clbeta, 'f') X(Clp, 'f') X(Clr, 'f') X(Cldelta_a, 'f') X(Cldelta_r, 'f')        \
  X(Cn0, 'f') X(Cnbeta, 'f') X(Cnp, 'f') X(Cnr, 'f') X(Cndelta_a, 'f') X(Cndelta_r, 'f')        \
  X(turbulence_sigma, 'o') X(turbulence_length, 'o') X(turbulence_seed, 'o')

#define HUT_AERO_ENUM(name, rule) K_##name,
enum { HUT_AERO_KEYS(HUT_AERO_ENUM) K_NUMBER };
#define HUT_AERO_NAME(name, rule) #name,
static const char* kNumberKeys[] = {HUT_AERO_KEYS(HUT_AERO_NAME)};
#define HUT_AERO_RULE(name, rule) rule,
static const char kNumberRules[] = {HUT_AERO_KEYS(HUT_AERO_RULE)};

// actuator names, resolved in the aircraft's namespace (see resolve_actuator)
enum { A_AILERON, A_ELEVATOR, A_RUDDER, A_THROTTLE, A_NUMBER };
static const char* kActuatorKeys[] = {"aileron", "elevator", "rudder", "throttle"};

static const char* kAttributes[K_NUMBER + A_NUMBER] = {
    HUT_AERO_KEYS(HUT_AERO_NAME) "aileron", "elevator", "rudder", "throttle"};

// defaults of the optional keys
static const double kOptionalDefault[] = {[K_turbulence_sigma] = 0.0,
                                          [K_turbulence_length] = 200.0,
                                          [K_turbulence_seed] = 0.0};

// plugin_state layout
enum { S_GUST_X, S_GUST_Y, S_GUST_Z, S_COUNTER, S_SEED, S_NUMBER };

typedef struct {
  double k[K_NUMBER];  // coefficients, indexed by K_*
  int body;            // body carrying the instance
  int actuator[A_NUMBER];
  int free_dof;        // first dof of the body's free joint if the body is a free root, else -1
  int free_jnt;
} AeroInstance;

// ------------------------------------------------------------------------ helpers

static const char* body_name(const mjModel* m, int body) {
  const char* name = mj_id2name(m, mjOBJ_BODY, body);
  return name ? name : "(unnamed)";
}

static int instance_body(const mjModel* m, int instance) {
  for (int b = 0; b < m->nbody; b++) {
    if (m->body_plugin[b] == instance) return b;
  }
  return -1;
}

// Actuators are looked up as <namespace><value>, where the namespace is the body's name up to and
// including its last '/': a scene that attaches an airframe with prefix "UAVz1/" renames body
// "aircraft" to "UAVz1/aircraft" and actuator "aileron" to "UAVz1/aileron", but not the config.
static int resolve_actuator(const mjModel* m, int body, const char* value) {
  const char* bname = body_name(m, body);
  const char* slash = strrchr(bname, '/');
  size_t nprefix = slash ? (size_t)(slash - bname + 1) : 0;
  char full[512];
  if (nprefix + strlen(value) + 1 > sizeof(full)) return -1;
  memcpy(full, bname, nprefix);
  strcpy(full + nprefix, value);
  return mj_name2id(m, mjOBJ_ACTUATOR, full);
}

// counter-based generator: splitmix64 of (seed, counter, stream)
static uint64_t splitmix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

static double uniform01(uint64_t seed, uint64_t counter, uint64_t stream) {
  uint64_t h = splitmix64(splitmix64(seed) ^ splitmix64(counter * 8 + stream));
  return ((double)(h >> 11) + 0.5) * (1.0 / 9007199254740992.0);  // (0, 1)
}

static double normal(uint64_t seed, uint64_t counter, int axis) {
  double u1 = uniform01(seed, counter, 2 * axis), u2 = uniform01(seed, counter, 2 * axis + 1);
  return sqrt(-2.0 * log(u1)) * cos(2.0 * mjPI * u2);
}

static double logistic(double x) {
  if (x >= 0) return 1.0 / (1.0 + exp(-x));
  double z = exp(x);
  return z / (1.0 + z);
}

// current deflection (rad) or throttle (0..1) of an actuator: its activation when it has
// dynamics (servo lag), else its control clamped to the control range
static double actuator_value(const mjModel* m, const mjData* d, int id) {
  int adr = m->actuator_actadr[id];
  if (adr >= 0) return d->act[adr + m->actuator_actnum[id] - 1];
  double u = d->ctrl[id];
  if (m->actuator_ctrllimited[id]) {
    u = mju_clip(u, m->actuator_ctrlrange[2 * id], m->actuator_ctrlrange[2 * id + 1]);
  }
  return u;
}

// ------------------------------------------------------------------------ configuration

static void parse_config(const mjModel* m, int instance, AeroInstance* a) {
  const char* bname = body_name(m, a->body);
  for (int i = 0; i < K_NUMBER; i++) {
    const char* text = mj_getPluginConfig(m, instance, kNumberKeys[i]);
    char rule = kNumberRules[i];
    if (!text || !text[0]) {
      if (rule == 'o') {
        a->k[i] = kOptionalDefault[i];
        continue;
      }
      mju_error("hut.aero: body '%s' is missing config key '%s': add "
                "<config key=\"%s\" value=\"...\"/> to its <plugin plugin=\"hut.aero\"> element",
                bname, kNumberKeys[i], kNumberKeys[i]);
      return;
    }
    char* end = NULL;
    double value = strtod(text, &end);
    while (end && (*end == ' ' || *end == '\t' || *end == '\n')) end++;
    if (end == text || (end && *end)) {
      mju_error("hut.aero: body '%s' config key '%s' is not a number: '%s'; give one decimal "
                "value", bname, kNumberKeys[i], text);
      return;
    }
    if (!isfinite(value)) {
      mju_error("hut.aero: body '%s' config key '%s' is not finite (%s); give a finite value",
                bname, kNumberKeys[i], text);
      return;
    }
    if (rule == 'p' && !(value > 0)) {
      mju_error("hut.aero: body '%s' config key '%s' must be positive, got %s", bname,
                kNumberKeys[i], text);
      return;
    }
    if ((rule == 'n' || rule == 'o') && value < 0) {
      mju_error("hut.aero: body '%s' config key '%s' must be >= 0, got %s", bname,
                kNumberKeys[i], text);
      return;
    }
    a->k[i] = value;
  }
  for (int i = 0; i < A_NUMBER; i++) {
    const char* text = mj_getPluginConfig(m, instance, kActuatorKeys[i]);
    if (!text || !text[0]) {
      mju_error("hut.aero: body '%s' is missing config key '%s' (the name of its %s actuator)",
                bname, kActuatorKeys[i], kActuatorKeys[i]);
      return;
    }
    a->actuator[i] = resolve_actuator(m, a->body, text);
    if (a->actuator[i] < 0) {
      mju_error("hut.aero: body '%s' config key '%s' names actuator '%s', which the model does "
                "not have (names resolve in the body's namespace, the part of its name up to the "
                "last '/')", bname, kActuatorKeys[i], text);
      return;
    }
  }
}

// ------------------------------------------------------------------------ aerodynamics

// Body-frame (FRD) aerodynamic and propulsive force and moment, Beard & McLain ch. 4.
// vel: air-relative velocity (u, v, w); omega: (p, q, r); delta: aileron, elevator, rudder,
// throttle. Writes force[3], moment[3] (FRD) and air[4] = (Va, alpha, beta, qbar).
static void aero_frd(const double* k, const double vel[3], const double omega[3],
                     const double delta[4], double force[3], double moment[3], double air[4]) {
  double u = vel[0], v = vel[1], w = vel[2];
  double Va = sqrt(u * u + v * v + w * w);
  double da = delta[0], de = delta[1], dr = delta[2], dt = delta[3];
  double rho = k[K_rho], S = k[K_S], b = k[K_b], c = k[K_c];

  double prop = 0.5 * rho * k[K_S_prop] * k[K_C_prop] *
                ((k[K_k_motor] * dt) * (k[K_k_motor] * dt) - Va * Va);
  double thrust = prop > 0 ? prop : 0;  // a freewheeling propeller: no windmill drag

  force[0] = thrust;
  force[1] = force[2] = 0;
  moment[0] = moment[1] = moment[2] = 0;
  air[0] = Va;
  air[1] = air[2] = air[3] = 0;
  if (Va < 1e-9) return;

  double alpha = atan2(w, u), beta = asin(mju_clip(v / Va, -1, 1));
  double qbar = 0.5 * rho * Va * Va;
  double ph = b * omega[0] / (2 * Va), qh = c * omega[1] / (2 * Va), rh = b * omega[2] / (2 * Va);

  // lift: linear attached flow blended into a flat plate past stall
  double sigma = 1.0 - logistic(-k[K_M] * (alpha - k[K_alpha0])) *
                           logistic(k[K_M] * (alpha + k[K_alpha0]));
  double sa = sin(alpha), ca = cos(alpha);
  double CL_lin = k[K_CL0] + k[K_CLalpha] * alpha + k[K_CLq] * qh + k[K_CLdelta_e] * de;
  double CL = (1 - sigma) * CL_lin + sigma * 2 * (alpha >= 0 ? 1 : -1) * sa * sa * ca;

  // drag: parabolic polar on the attached-flow lift, blended into flat-plate drag past stall
  double AR = b * b / S;
  double CD_polar = k[K_CDp] + CL_lin * CL_lin / (mjPI * k[K_e] * AR);
  double CD = (1 - sigma) * CD_polar + sigma * (k[K_CDp] + 2 * sa * sa) + k[K_CDq] * qh +
              k[K_CDdelta_e] * fabs(de);

  double CY = k[K_CY0] + k[K_CYbeta] * beta + k[K_CYp] * ph + k[K_CYr] * rh +
              k[K_CYdelta_a] * da + k[K_CYdelta_r] * dr;
  double Cl = k[K_Cl0] + k[K_Clbeta] * beta + k[K_Clp] * ph + k[K_Clr] * rh +
              k[K_Cldelta_a] * da + k[K_Cldelta_r] * dr;
  double Cm = k[K_Cm0] + k[K_Cmalpha] * alpha + k[K_Cmq] * qh + k[K_Cmdelta_e] * de;
  double Cn = k[K_Cn0] + k[K_Cnbeta] * beta + k[K_Cnp] * ph + k[K_Cnr] * rh +
              k[K_Cndelta_a] * da + k[K_Cndelta_r] * dr;

  // stability axes (rotated by alpha) to body axes
  force[0] += qbar * S * (-CD * ca + CL * sa);
  force[1] = qbar * S * CY;
  force[2] = qbar * S * (-CD * sa - CL * ca);
  moment[0] = qbar * S * b * Cl;
  moment[1] = qbar * S * c * Cm;
  moment[2] = qbar * S * b * Cn;
  air[1] = alpha;
  air[2] = beta;
  air[3] = qbar;
}

// velocity of the aircraft's centre of mass (world frame) and its angular velocity (world)
static void cg_velocity(const mjModel* m, const mjData* d, int body, double vel[3],
                        double omega[3]) {
  const double* cvel = d->cvel + 6 * body;  // at subtree_com of the root, world orientation
  int root = m->body_rootid[body];
  double offset[3], turn[3];
  mju_sub3(offset, d->subtree_com + 3 * body, d->subtree_com + 3 * root);
  mju_cross(turn, cvel, offset);
  mju_add3(vel, cvel + 3, turn);
  mju_copy3(omega, cvel);
}

// ------------------------------------------------------------------------ plugin callbacks

static int aero_nstate(const mjModel* m, int instance) { return S_NUMBER; }

static int aero_init(const mjModel* m, mjData* d, int instance) {
  // parse first: mju_error leaves nothing allocated behind
  AeroInstance parsed;
  memset(&parsed, 0, sizeof(parsed));
  parsed.body = instance_body(m, instance);
  if (parsed.body < 0) {
    mju_error("hut.aero: plugin instance %d is not attached to a body: put <plugin "
              "instance=\"...\"/> inside the aircraft's <body>", instance);
    return -1;
  }
  parse_config(m, instance, &parsed);
  parsed.free_dof = parsed.free_jnt = -1;
  int jnt = m->body_jntadr[parsed.body];
  if (m->body_parentid[parsed.body] == 0 && jnt >= 0 && m->jnt_type[jnt] == mjJNT_FREE) {
    parsed.free_dof = m->jnt_dofadr[jnt];
    parsed.free_jnt = jnt;
  }
  AeroInstance* a = (AeroInstance*)malloc(sizeof(AeroInstance));
  if (!a) return -1;
  *a = parsed;
  d->plugin_data[instance] = (uintptr_t)a;
  return 0;
}

static void aero_destroy(mjData* d, int instance) {
  free((void*)d->plugin_data[instance]);
  d->plugin_data[instance] = 0;
}

static void aero_reset(const mjModel* m, mjtNum* state, void* data, int instance) {
  const char* seed = mj_getPluginConfig(m, instance, "turbulence_seed");
  mju_zero(state, S_NUMBER);
  state[S_SEED] = (seed && seed[0]) ? strtod(seed, NULL) : 0.0;
}

static void aero_compute(const mjModel* m, mjData* d, int instance, int capability_bit) {
  const AeroInstance* a = (const AeroInstance*)d->plugin_data[instance];
  const mjtNum* gust = d->plugin_state + m->plugin_stateadr[instance];
  int body = a->body;
  const double* R = d->xmat + 9 * body;  // body to world

  double vel_w[3], omega_w[3], rel_w[3], vel_b[3], omega_b[3];
  cg_velocity(m, d, body, vel_w, omega_w);
  mju_sub3(rel_w, vel_w, m->opt.wind);
  mju_mulMatTVec3(vel_b, R, rel_w);
  mju_mulMatTVec3(omega_b, R, omega_w);

  // FLU -> FRD
  double vel[3] = {vel_b[0] - gust[0], -(vel_b[1] - gust[1]), -(vel_b[2] - gust[2])};
  double omega[3] = {omega_b[0], -omega_b[1], -omega_b[2]};
  double delta[4];
  for (int i = 0; i < A_NUMBER; i++) delta[i] = actuator_value(m, d, a->actuator[i]);

  double f[3], mo[3], air[4];
  aero_frd(a->k, vel, omega, delta, f, mo, air);
  double force_b[3] = {f[0], -f[1], -f[2]}, moment_b[3] = {mo[0], -mo[1], -mo[2]};
  double check = 0;  // NaN or inf if any input or output is
  for (int i = 0; i < 3; i++) check += vel[i] + omega[i] + force_b[i] + moment_b[i];
  for (int i = 0; i < A_NUMBER; i++) check += delta[i];
  if (!isfinite(check)) {
    mju_error("hut.aero: aircraft '%s' reached a non-finite state at t=%g s (air-relative "
              "velocity %g %g %g m/s, rates %g %g %g rad/s, surfaces %g %g %g, throttle %g); "
              "check the state you set and the actions you sent", body_name(m, body), d->time,
              vel[0], vel[1], vel[2], omega[0], omega[1], omega[2], delta[0], delta[1],
              delta[2], delta[3]);
    return;
  }

  double force_w[3], moment_w[3];
  mju_mulMatVec3(force_w, R, force_b);
  mju_mulMatVec3(moment_w, R, moment_b);
  const double* cg = d->subtree_com + 3 * body;
  if (a->free_dof >= 0) {
    // free root body: linear dofs take the world force, rotational dofs the body-frame torque
    // about the joint anchor (the body origin)
    double arm[3], lever[3], torque_w[3], torque_b[3];
    mju_sub3(arm, cg, d->xanchor + 3 * a->free_jnt);
    mju_cross(lever, arm, force_w);
    mju_add3(torque_w, moment_w, lever);
    mju_mulMatTVec3(torque_b, R, torque_w);
    mjtNum* qfrc = d->qfrc_passive + a->free_dof;
    mju_addTo3(qfrc, force_w);
    mju_addTo3(qfrc + 3, torque_b);
  } else {
    mj_applyFT(m, d, force_w, moment_w, cg, body, d->qfrc_passive);
  }
}

static void aero_advance(const mjModel* m, mjData* d, int instance) {
  const AeroInstance* a = (const AeroInstance*)d->plugin_data[instance];
  double sigma = a->k[K_turbulence_sigma], length = a->k[K_turbulence_length];
  mjtNum* state = d->plugin_state + m->plugin_stateadr[instance];
  if (sigma <= 0 || length <= 0) return;
  double vel_w[3], omega_w[3], rel_w[3];
  cg_velocity(m, d, a->body, vel_w, omega_w);
  mju_sub3(rel_w, vel_w, m->opt.wind);
  double Va = mju_max(mju_norm3(rel_w), 1.0);
  double phi = exp(-Va * m->opt.timestep / length);  // correlation over one step
  double kick = sigma * sqrt(1 - phi * phi);
  uint64_t seed = (uint64_t)(int64_t)state[S_SEED], counter = (uint64_t)state[S_COUNTER];
  for (int i = 0; i < 3; i++) {
    state[S_GUST_X + i] = phi * state[S_GUST_X + i] + kick * normal(seed, counter, i);
  }
  state[S_COUNTER] += 1;
}

mjPLUGIN_LIB_INIT(hut_aero) {
  mjpPlugin plugin;
  mjp_defaultPlugin(&plugin);
  plugin.name = "hut.aero";
  plugin.capabilityflags = mjPLUGIN_PASSIVE;
  plugin.nattribute = K_NUMBER + A_NUMBER;
  plugin.attributes = kAttributes;
  plugin.nstate = aero_nstate;
  plugin.init = aero_init;
  plugin.destroy = aero_destroy;
  plugin.reset = aero_reset;
  plugin.compute = aero_compute;
  plugin.advance = aero_advance;
  mjp_registerPlugin(&plugin);
}
