/*
 * _core.c - the CPython binding of firmware/core: navctl._core (double) and, built with
 * -DNAVCTL_REAL_FLOAT, navctl._core_f (float). Only the binding lives here: every number comes
 * from the core's own calls (mfac_*, apf_*, pm_*), the SPEC 2.3 plant twin and the scenario
 * loader of the host programs, evaluated with the project's flags (setup.py).
 *
 *   Tracker        the ILC-MFAC tracker (mfac_t) as a Python object: step/end_iteration/...
 *   track(...)     the whole SPEC 2.3 experiment of navctl-track, GIL released
 *   plan(...)      the whole plan of navctl-plan, GIL released
 *   PlannerSession the planner one pass at a time (apf_t), for users who sense their own world
 *
 * Thread safety: the per-step methods hold the GIL for their whole call (each call is atomic
 * on its object); the whole-run calls work only on state they own and release the GIL.
 * Errors: every core status is mapped to an exception of navctl._errors (make_error).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "apf.h"
#include "geometry.h"
#include "mfac.h"
#include "pathmetrics.h"
#include "plan_run.h"
#include "scenario.h"
#include "tracking_experiment.h"
#include "tracking_plant.h"

#ifdef NAVCTL_REAL_FLOAT
#define MOD_NAME "_core_f"
#define REAL_NAME "float"
#define MOD_INIT PyInit__core_f
#else
#define MOD_NAME "_core"
#define REAL_NAME "double"
#define MOD_INIT PyInit__core
#endif

/* navctl._errors.make_error(status, message, param, u) -> exception instance */
static PyObject *g_make_error = NULL;

/* Raises the exception of status s with message msg (param: the parameter's name or NULL;
 * u: the safe output of a failed step, NAN for none). Always returns NULL. */
static PyObject *raise_status(int s, const char *msg, const char *param, double u)
{
    PyObject *exc = PyObject_CallFunction(g_make_error, "isz" "d", s, msg, param, u);
    if (exc != NULL) {
        PyErr_SetObject((PyObject *)Py_TYPE(exc), exc);
        Py_DECREF(exc);
    }
    return NULL;
}

static PyObject *raise_core(navctl_status_t s, double u)
{
    return raise_status((int)s, navctl_status_str(s), navctl_status_param(s), u);
}

/* ------------------------------------------------------------------ argument conversion */

/* A real value: any object with __float__ or __index__ (float, int, numpy scalars) but bool.
 * 1 on success; 0 with TypeError set. An int too large for a double gives +-inf (which the
 * core's range check then refuses, naming the parameter). */
static int get_real_arg(PyObject *v, const char *name, double *out)
{
    if (PyFloat_CheckExact(v)) {
        *out = PyFloat_AS_DOUBLE(v);
        return 1;
    }
    PyNumberMethods *nb = Py_TYPE(v)->tp_as_number;
    if (PyBool_Check(v) || nb == NULL || (nb->nb_float == NULL && nb->nb_index == NULL)) {
        PyErr_Format(PyExc_TypeError, "%s must be a number, not %.100s", name, Py_TYPE(v)->tp_name);
        return 0;
    }
    double d = PyFloat_AsDouble(v);
    if (d == -1.0 && PyErr_Occurred()) {
        if (!PyErr_ExceptionMatches(PyExc_OverflowError)) { return 0; }
        PyErr_Clear();
        PyObject *zero = PyLong_FromLong(0);
        if (zero == NULL) { return 0; }
        const int neg = PyObject_RichCompareBool(v, zero, Py_LT);
        Py_DECREF(zero);
        if (neg < 0) { return 0; }
        d = neg ? -HUGE_VAL : HUGE_VAL;
    }
    *out = d;
    return 1;
}

/* An integer value (int or an object with __index__, not bool): 1 on success; 0 with
 * TypeError set. Values outside long are clamped (the range check then names the parameter). */
static int get_long_arg(PyObject *v, const char *name, long *out)
{
    if (PyBool_Check(v) || !PyIndex_Check(v)) {
        PyErr_Format(PyExc_TypeError, "%s must be an integer, not %.100s", name, Py_TYPE(v)->tp_name);
        return 0;
    }
    PyObject *i = PyNumber_Index(v);
    if (i == NULL) { return 0; }
    int overflow = 0;
    long x = PyLong_AsLongAndOverflow(i, &overflow);
    Py_DECREF(i);
    if (x == -1 && PyErr_Occurred()) { return 0; }
    if (overflow != 0) { x = overflow > 0 ? LONG_MAX : LONG_MIN; }
    *out = x;
    return 1;
}

static const char *get_str_arg(PyObject *v, const char *name)
{
    if (!PyUnicode_Check(v)) {
        PyErr_Format(PyExc_TypeError, "%s must be a string, not %.100s", name, Py_TYPE(v)->tp_name);
        return NULL;
    }
    return PyUnicode_AsUTF8(v);
}

/* ------------------------------------------------------------------ tracker configuration */

/* The tracker's keywords: SPEC section 1 names ("lambda_" for Python's keyword; "lambda" is
 * accepted too, through **kwargs) and the actuator limit. The MFAC family (form, L, m) adds
 * its rows here. */
typedef struct {
    mfac_config_t cfg; /* the actuator limit is cfg.u_lim (0 = none) */
} tracker_setup_t;

enum { TK_LAW, TK_REAL, TK_K, TK_ULIM, TK_NONE };

typedef struct {
    const char *name;
    int kind;
    size_t off; /* offset of the navctl_real_t field in mfac_config_t (TK_REAL) */
} tkey_t;

static const tkey_t TRACKER_KEYS[] = {
    {"law", TK_LAW, 0},
    {"alpha", TK_REAL, offsetof(mfac_config_t, alpha)},
    {"eta", TK_REAL, offsetof(mfac_config_t, eta)},
    {"rho", TK_REAL, offsetof(mfac_config_t, rho)},
    {"lambda_", TK_REAL, offsetof(mfac_config_t, lambda)},
    {"lambda", TK_REAL, offsetof(mfac_config_t, lambda)},
    {"mu", TK_REAL, offsetof(mfac_config_t, mu)},
    {"beta", TK_REAL, offsetof(mfac_config_t, beta)},
    {"phi1", TK_REAL, offsetof(mfac_config_t, phi1)},
    {"eps", TK_REAL, offsetof(mfac_config_t, eps)},
    {"K", TK_K, 0},
    {"u_lim", TK_ULIM, offsetof(mfac_config_t, u_lim)},
    {NULL, TK_NONE, 0},
};

static const tkey_t *tkey_find(const char *name)
{
    for (const tkey_t *k = TRACKER_KEYS; k->name != NULL; ++k) {
        if (strcmp(k->name, name) == 0) { return k; }
    }
    return NULL;
}

/* Applies one tracker keyword to *ts. Returns 1 if applied, 0 if name is not a tracker key,
 * -1 with an exception set. Values are not range-checked here: mfac_validate does it (an
 * unknown law or an out-of-range K is stored as a value the core rejects with its code). */
static int tracker_apply(tracker_setup_t *ts, const char *name, PyObject *v)
{
    const tkey_t *k = tkey_find(name);
    if (k == NULL) { return 0; }
    switch (k->kind) {
    case TK_LAW: {
        const char *s = get_str_arg(v, "law");
        if (s == NULL) { return -1; }
        if (strcmp(s, "conventional") == 0) { ts->cfg.law = MFAC_LAW_CONVENTIONAL; }
        else if (strcmp(s, "exponential") == 0) { ts->cfg.law = MFAC_LAW_EXPONENTIAL; }
        else { ts->cfg.law = (mfac_law_t)-1; }
        return 1;
    }
    case TK_REAL: {
        double d;
        if (!get_real_arg(v, k->name, &d)) { return -1; }
        *(navctl_real_t *)((char *)&ts->cfg + k->off) = (navctl_real_t)d;
        return 1;
    }
    case TK_K: {
        long K;
        if (!get_long_arg(v, "K", &K)) { return -1; }
        ts->cfg.K = (K < 0 || K > (long)UINT32_MAX) ? 0u : (uint32_t)K;
        return 1;
    }
    case TK_ULIM: {
        double d = 0.0; /* None: no limit (0) */
        if (v != Py_None && !get_real_arg(v, "u_lim", &d)) { return -1; }
        *(navctl_real_t *)((char *)&ts->cfg + k->off) = (navctl_real_t)d;
        return 1;
    }
    default:
        return 0;
    }
}

/* Checks the setup with the core's own validation (mfac_validate, the actuator limit included);
 * raises ParameterError naming the first invalid parameter. */
static int tracker_check(const tracker_setup_t *ts)
{
    navctl_status_t s = mfac_validate(&ts->cfg);
    if (s != NAVCTL_OK) {
        raise_core(s, NAN);
        return 0;
    }
    return 1;
}

static const char *law_name(mfac_law_t law)
{
    return law == MFAC_LAW_EXPONENTIAL ? "exponential" : "conventional";
}

/* The configuration as the keywords that rebuild it (pickle, repr, Tracker(**config)). */
static PyObject *tracker_config_dict(const mfac_config_t *c)
{
    return Py_BuildValue("{s:s,s:d,s:d,s:d,s:d,s:d,s:d,s:d,s:d,s:I,s:N,s:s}",
                         "law", law_name(c->law), "alpha", (double)c->alpha, "eta", (double)c->eta,
                         "rho", (double)c->rho, "lambda_", (double)c->lambda, "mu", (double)c->mu,
                         "beta", (double)c->beta, "phi1", (double)c->phi1, "eps", (double)c->eps,
                         "K", (unsigned)c->K, "u_lim",
                         c->u_lim != (navctl_real_t)0.0 ? PyFloat_FromDouble((double)c->u_lim) : Py_NewRef(Py_None),
                         "real", REAL_NAME);
}

/* ------------------------------------------------------------------ Tracker type */

typedef struct {
    PyObject_HEAD
    mfac_t t; /* ~33 kB (double): lives inside the Python object */
} TrackerObject;

/* Configures self from kwargs (positional arguments are refused): the SPEC defaults, then
 * the keywords, then mfac_configure. self is unchanged on error. */
static int tracker_setup_from(TrackerObject *self, PyObject *args, PyObject *kwargs)
{
    if (args != NULL && PyTuple_GET_SIZE(args) != 0) {
        PyErr_SetString(PyExc_TypeError, "Tracker() takes keyword arguments only");
        return 0;
    }
    tracker_setup_t ts;
    mfac_config_default(&ts.cfg);
    if (kwargs != NULL) {
        PyObject *key;
        PyObject *val;
        Py_ssize_t pos = 0;
        while (PyDict_Next(kwargs, &pos, &key, &val)) {
            const char *name = PyUnicode_Check(key) ? PyUnicode_AsUTF8(key) : NULL;
            if (name == NULL) { return 0; }
            if (strcmp(name, "real") == 0) {
                const char *r = get_str_arg(val, "real");
                if (r == NULL) { return 0; }
                if (strcmp(r, REAL_NAME) != 0) {
                    PyErr_Format(PyExc_ValueError, "this type is the %s build (real=%R)", REAL_NAME, val);
                    return 0;
                }
                continue;
            }
            int r = tracker_apply(&ts, name, val);
            if (r < 0) { return 0; }
            if (r == 0) {
                PyErr_Format(PyExc_TypeError, "Tracker() got an unexpected keyword argument '%s'", name);
                return 0;
            }
        }
    }
    if (!tracker_check(&ts)) { return 0; }
    navctl_status_t s = mfac_configure(&self->t, &ts.cfg);
    if (s != NAVCTL_OK) {
        raise_core(s, NAN);
        return 0;
    }
    return 1;
}

static PyObject *Tracker_new(PyTypeObject *type, PyObject *args, PyObject *kwargs)
{
    TrackerObject *self = (TrackerObject *)type->tp_alloc(type, 0);
    if (self == NULL) { return NULL; }
    if (!tracker_setup_from(self, args, kwargs)) {
        Py_DECREF(self);
        return NULL;
    }
    return (PyObject *)self;
}

static inline int fast_real(PyObject *v, double *out)
{
    if (PyFloat_CheckExact(v)) {
        *out = PyFloat_AS_DOUBLE(v);
        return 1;
    }
    return get_real_arg(v, "argument", out);
}

PyDoc_STRVAR(Tracker_step_doc,
"step(y, yd_next, /) -> u\n\n"
"One control step k: y = y[k], yd_next = yd[k+1]; returns u[k] (clamped to +-u_lim when the\n"
"tracker has an actuator limit). Valid for k = 1..K; then end_iteration(). On error the state\n"
"is unchanged and the exception's .u is the last finite u (the safe output).");

static PyObject *Tracker_step(TrackerObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 2) {
        PyErr_Format(PyExc_TypeError, "step() takes 2 arguments (y, yd_next), %zd given", nargs);
        return NULL;
    }
    double y;
    double yd;
    if (!fast_real(args[0], &y) || !fast_real(args[1], &yd)) { return NULL; }
    navctl_real_t u;
    navctl_status_t s = mfac_step(&self->t, (navctl_real_t)y, (navctl_real_t)yd, &u);
    if (s != NAVCTL_OK) { return raise_core(s, (double)u); }
    return PyFloat_FromDouble((double)u);
}

PyDoc_STRVAR(Tracker_end_iteration_doc,
"end_iteration(y_last, /)\n\n"
"Ends the iteration with y[K+1] (after K steps): the ILC memory moves on, the next step is k = 1.");

static PyObject *Tracker_end_iteration(TrackerObject *self, PyObject *arg)
{
    double y;
    if (!fast_real(arg, &y)) { return NULL; }
    navctl_status_t s = mfac_end_iteration(&self->t, (navctl_real_t)y);
    if (s != NAVCTL_OK) { return raise_core(s, NAN); }
    Py_RETURN_NONE;
}

PyDoc_STRVAR(Tracker_metrics_doc,
"metrics() -> (mse, max_abs_e)\n\n"
"Tracking error of the last ended iteration (SPEC: sum of e[k]^2 for k = 2..K+1, in order, / K).");

static PyObject *Tracker_metrics(TrackerObject *self, PyObject *Py_UNUSED(ignored))
{
    navctl_real_t mse;
    navctl_real_t mx;
    navctl_status_t s = mfac_last_metrics(&self->t, &mse, &mx);
    if (s != NAVCTL_OK) { return raise_core(s, NAN); }
    return Py_BuildValue("(dd)", (double)mse, (double)mx);
}

PyDoc_STRVAR(Tracker_reset_doc,
"reset()\n\nForgets the learned memory: iteration 1, k = 1 (the configuration stays).");

static PyObject *Tracker_reset(TrackerObject *self, PyObject *Py_UNUSED(ignored))
{
    navctl_status_t s = mfac_reset(&self->t);
    if (s != NAVCTL_OK) { return raise_core(s, NAN); }
    Py_RETURN_NONE;
}

PyDoc_STRVAR(Tracker_save_state_doc,
"save_state() -> bytes\n\n"
"The learned state (the firmware's format, mfac_save_state: magic NVMF, CRC-32), at an iteration\n"
"boundary after at least one iteration.");

static PyObject *Tracker_save_state(TrackerObject *self, PyObject *Py_UNUSED(ignored))
{
    const size_t n = mfac_state_size(&self->t);
    PyObject *b = PyBytes_FromStringAndSize(NULL, (Py_ssize_t)n);
    if (b == NULL) { return NULL; }
    size_t len = 0;
    navctl_status_t s = mfac_save_state(&self->t, (uint8_t *)PyBytes_AS_STRING(b), n, &len);
    if (s != NAVCTL_OK) {
        Py_DECREF(b);
        return raise_core(s, NAN);
    }
    return b;
}

PyDoc_STRVAR(Tracker_load_state_doc,
"load_state(data, /)\n\n"
"Loads a learned state from save_state() (or the firmware's file) at an iteration boundary; the\n"
"next iteration continues the saved run. Raises for corrupt data or another configuration.");

static PyObject *Tracker_load_state(TrackerObject *self, PyObject *arg)
{
    Py_buffer view;
    if (PyObject_GetBuffer(arg, &view, PyBUF_SIMPLE) != 0) { return NULL; }
    navctl_status_t s = mfac_load_state(&self->t, (const uint8_t *)view.buf, (size_t)view.len);
    PyBuffer_Release(&view);
    if (s != NAVCTL_OK) { return raise_core(s, NAN); }
    Py_RETURN_NONE;
}

static PyObject *Tracker_config(TrackerObject *self, void *Py_UNUSED(closure))
{
    return tracker_config_dict(&self->t.cfg);
}

static PyObject *Tracker_reduce(TrackerObject *self, PyObject *Py_UNUSED(ignored))
{
    /* the configuration only (a fresh tracker); the learned memory travels as save_state() */
    PyObject *cfg = tracker_config_dict(&self->t.cfg);
    if (cfg == NULL) { return NULL; }
    PyObject *r = Py_BuildValue("(O()O)", (PyObject *)Py_TYPE(self), cfg);
    Py_DECREF(cfg);
    return r;
}

static PyObject *Tracker_setstate(TrackerObject *self, PyObject *state)
{
    if (!PyDict_Check(state)) {
        PyErr_SetString(PyExc_TypeError, "Tracker state must be a dict of keywords");
        return NULL;
    }
    if (!tracker_setup_from(self, NULL, state)) { return NULL; }
    Py_RETURN_NONE;
}

static PyObject *Tracker_repr(TrackerObject *self)
{
    const mfac_config_t *c = &self->t.cfg;
    PyObject *a = PyFloat_FromDouble((double)c->alpha);
    if (a == NULL) { return NULL; }
    PyObject *r = PyUnicode_FromFormat("navctl.Tracker(law='%s', alpha=%R, K=%u, real='%s'; "
                                       "iterations_done=%u, k=%u)", law_name(c->law), a,
                                       (unsigned)c->K, REAL_NAME, mfac_iterations_done(&self->t),
                                       (unsigned)self->t.k);
    Py_DECREF(a);
    return r;
}

static PyObject *Tracker_get_iterations_done(TrackerObject *self, void *Py_UNUSED(c))
{
    return PyLong_FromUnsignedLong(mfac_iterations_done(&self->t));
}

static PyObject *Tracker_get_k(TrackerObject *self, void *Py_UNUSED(c))
{
    return PyLong_FromUnsignedLong(self->t.k);
}

static PyObject *Tracker_get_K(TrackerObject *self, void *Py_UNUSED(c))
{
    return PyLong_FromUnsignedLong(self->t.cfg.K);
}

static PyObject *Tracker_get_law(TrackerObject *self, void *Py_UNUSED(c))
{
    return PyUnicode_FromString(law_name(self->t.cfg.law));
}

static PyObject *Tracker_get_u_lim(TrackerObject *self, void *Py_UNUSED(c))
{
    if (self->t.cfg.u_lim == (navctl_real_t)0.0) { Py_RETURN_NONE; }
    return PyFloat_FromDouble((double)self->t.cfg.u_lim);
}

static PyObject *Tracker_get_real(TrackerObject *Py_UNUSED(self), void *Py_UNUSED(c))
{
    return PyUnicode_FromString(REAL_NAME);
}

static PyMethodDef Tracker_methods[] = {
    {"step", (PyCFunction)(void (*)(void))Tracker_step, METH_FASTCALL, Tracker_step_doc},
    {"end_iteration", (PyCFunction)Tracker_end_iteration, METH_O, Tracker_end_iteration_doc},
    {"metrics", (PyCFunction)Tracker_metrics, METH_NOARGS, Tracker_metrics_doc},
    {"reset", (PyCFunction)Tracker_reset, METH_NOARGS, Tracker_reset_doc},
    {"save_state", (PyCFunction)Tracker_save_state, METH_NOARGS, Tracker_save_state_doc},
    {"load_state", (PyCFunction)Tracker_load_state, METH_O, Tracker_load_state_doc},
    {"__reduce__", (PyCFunction)Tracker_reduce, METH_NOARGS, "pickle: the configuration"},
    {"__setstate__", (PyCFunction)Tracker_setstate, METH_O, "pickle: reconfigure"},
    {NULL, NULL, 0, NULL},
};

static PyGetSetDef Tracker_getset[] = {
    {"iterations_done", (getter)Tracker_get_iterations_done, NULL, "iterations completed so far", NULL},
    {"k", (getter)Tracker_get_k, NULL, "next step index (1..K; K+1: waiting for end_iteration)", NULL},
    {"K", (getter)Tracker_get_K, NULL, "steps per iteration", NULL},
    {"law", (getter)Tracker_get_law, NULL, "control law", NULL},
    {"u_lim", (getter)Tracker_get_u_lim, NULL, "actuator limit |u| <= u_lim (None: none)", NULL},
    {"real", (getter)Tracker_get_real, NULL, "the core's real type: 'double' or 'float'", NULL},
    {"config", (getter)Tracker_config, NULL, "the keywords that rebuild this tracker", NULL},
    {NULL, NULL, NULL, NULL, NULL},
};

PyDoc_STRVAR(Tracker_doc,
"Tracker(*, law='conventional', alpha=1.0, eta=1.0, rho=0.2, lambda_=1.0, mu=2.0, beta=0.4,\n"
"        phi1=0.4, eps=0.01, K=500, u_lim=None)\n\n"
"The firmware's ILC-MFAC tracker (firmware/core/mfac), " REAL_NAME " build. Keywords are SPEC\n"
"section 1's parameters with its defaults; a value SPEC rejects raises navctl.ParameterError\n"
"(a ValueError) naming the parameter. u_lim: actuator limit without windup (cfg.u_lim).");

static PyTypeObject TrackerType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "navctl." MOD_NAME ".Tracker",
    .tp_basicsize = sizeof(TrackerObject),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = Tracker_doc,
    .tp_new = Tracker_new,
    .tp_repr = (reprfunc)Tracker_repr,
    .tp_methods = Tracker_methods,
    .tp_getset = Tracker_getset,
};

/* ------------------------------------------------------------------ track: the experiment */

/* navctl.track's sink: mse/mx (iterations entries), and when y_tr != NULL the trace (rows of
 * K+1: y[k], yd[k], u[k], u[K+1] = NaN; NaN after a divergence). */
typedef struct {
    double *mse;
    double *mx;
    double *y_tr;
    double *yd_tr;
    double *u_tr;
    size_t row;   /* K + 1 */
    long n_rows;  /* trace rows started (the diverged iteration included) */
} track_buffers_t;

static void track_on_step(void *ctx, long n, unsigned k, double y, double yd, double u)
{
    track_buffers_t *b = ctx;
    const size_t base = (size_t)(n - 1) * b->row;
    if (n > b->n_rows) {
        for (size_t i = 0; i < b->row; ++i) {
            b->y_tr[base + i] = NAN;
            b->yd_tr[base + i] = NAN;
            b->u_tr[base + i] = NAN;
        }
        b->n_rows = n;
    }
    b->y_tr[base + k - 1u] = y;
    b->yd_tr[base + k - 1u] = yd;
    b->u_tr[base + k - 1u] = u;
}

static void track_on_iteration(void *ctx, long n, double mse, double mx)
{
    track_buffers_t *b = ctx;
    b->mse[n - 1] = mse;
    b->mx[n - 1] = mx;
}

static PyObject *new_real_buffer(size_t n)
{
    if (n > (size_t)PY_SSIZE_T_MAX / sizeof(double)) { return PyErr_NoMemory(); }
    return PyByteArray_FromStringAndSize(NULL, (Py_ssize_t)(n * sizeof(double)));
}

PyDoc_STRVAR(track_doc,
"track(params: dict, trace: bool) -> (status, n_done, message, mse, max_abs_e, y, yd, u, n_rows)\n\n"
"The SPEC 2.3 experiment of navctl-track (navctl.track wraps it). mse and max_abs_e are\n"
"bytearrays of doubles; y, yd, u (rows of K+1) are None unless trace. status: 0 done, 3 diverged.");

static PyObject *core_track(PyObject *Py_UNUSED(mod), PyObject *args)
{
    PyObject *params;
    int trace = 0;
    if (!PyArg_ParseTuple(args, "O!p:track", &PyDict_Type, &params, &trace)) { return NULL; }

    tracker_setup_t ts;
    mfac_config_default(&ts.cfg);
    tracking_experiment_t job;
    job.plant.ak = PLANT_AK_PAPER;
    job.plant.ak_const = 0.0;
    job.plant.model = PLANT_MODEL_PAPER;
    job.iterations = 100;
    job.diverge_limit = 1e6;
    const tracking_realism_t realism_off = TRACKING_REALISM_OFF;
    job.realism = realism_off;

    PyObject *key;
    PyObject *val;
    Py_ssize_t pos = 0;
    while (PyDict_Next(params, &pos, &key, &val)) {
        const char *name = PyUnicode_Check(key) ? PyUnicode_AsUTF8(key) : NULL;
        if (name == NULL) { return NULL; }
        if (strcmp(name, "u_lim") == 0) {
            PyErr_SetString(PyExc_TypeError, "track() got an unexpected keyword argument 'u_lim' "
                            "(navctl-track has no actuator limit; use Tracker(u_lim=...))");
            return NULL;
        }
        int r = tracker_apply(&ts, name, val);
        if (r < 0) { return NULL; }
        if (r > 0) { continue; }
        if (strcmp(name, "iterations") == 0) {
            long it;
            if (!get_long_arg(val, "iterations", &it)) { return NULL; }
            if (it < 1 || it > 1000000L) {
                return raise_status((int)NAVCTL_E_RANGE, "invalid iterations (1..1000000)", "iterations", NAN);
            }
            job.iterations = it;
        } else if (strcmp(name, "diverge_limit") == 0) {
            double d;
            if (!get_real_arg(val, "diverge_limit", &d)) { return NULL; }
            if (!isfinite(d) || !(d > 0.0)) {
                return raise_status((int)NAVCTL_E_RANGE, "invalid diverge_limit (finite, > 0)",
                                    "diverge_limit", NAN);
            }
            job.diverge_limit = d;
        } else if (strcmp(name, "a_k") == 0) {
            const char *s = get_str_arg(val, "a_k");
            if (s == NULL) { return NULL; }
            if (!tracking_plant_parse_ak(&job.plant, s)) {
                return raise_status((int)NAVCTL_E_RANGE, "invalid a_k (paper|hou|zero|const:V)", "a_k", NAN);
            }
        } else if (strcmp(name, "plant") == 0) {
            const char *s = get_str_arg(val, "plant");
            if (s == NULL) { return NULL; }
            if (!tracking_plant_parse_model(&job.plant, s)) {
                return raise_status((int)NAVCTL_E_RANGE, "invalid plant (paper|script)", "plant", NAN);
            }
        } else if (strcmp(name, "seed") == 0) {
            if (PyBool_Check(val) || !PyLong_Check(val)) {
                PyErr_Format(PyExc_TypeError, "seed must be an integer, not %.100s", Py_TYPE(val)->tp_name);
                return NULL;
            }
            const unsigned long long sd = PyLong_AsUnsignedLongLong(val);
            if (sd == (unsigned long long)-1 && PyErr_Occurred()) {
                PyErr_Clear();
                return raise_status((int)NAVCTL_E_RANGE, "invalid seed (0..2^64-1)", "seed", NAN);
            }
            job.realism.seed = (uint64_t)sd;
        } else if (strcmp(name, "noise_sigma") == 0 || strcmp(name, "disturbance_sigma") == 0 ||
                   strcmp(name, "y0_sigma") == 0 || strcmp(name, "ak_sigma") == 0) {
            double d;
            if (!get_real_arg(val, name, &d)) { return NULL; }
            if (!isfinite(d) || d < 0.0) {
                char m[96];
                snprintf(m, sizeof m, "invalid %s (finite, >= 0)", name);
                return raise_status((int)NAVCTL_E_RANGE, m, name, NAN);
            }
            double *slot = name[0] == 'n' ? &job.realism.noise_sigma
                         : name[0] == 'd' ? &job.realism.disturbance_sigma
                         : name[0] == 'y' ? &job.realism.y0_sigma : &job.realism.ak_sigma;
            *slot = d;
        } else {
            PyErr_Format(PyExc_TypeError, "track() got an unexpected keyword argument '%s'", name);
            return NULL;
        }
    }
    if (!tracker_check(&ts)) { return NULL; }

    mfac_t *t = PyMem_RawCalloc(1, sizeof *t);
    if (t == NULL) { return PyErr_NoMemory(); }
    navctl_status_t s = mfac_configure(t, &ts.cfg);
    if (s != NAVCTL_OK) {
        PyMem_RawFree(t);
        return raise_core(s, NAN);
    }
    const size_t nit = (size_t)job.iterations;
    const size_t row = (size_t)ts.cfg.K + 1u;
    const size_t ntr = trace ? nit * row : 0u;
    PyObject *b_mse = new_real_buffer(nit);
    PyObject *b_mx = new_real_buffer(nit);
    PyObject *b_y = trace ? new_real_buffer(ntr) : Py_NewRef(Py_None);
    PyObject *b_yd = trace ? new_real_buffer(ntr) : Py_NewRef(Py_None);
    PyObject *b_u = trace ? new_real_buffer(ntr) : Py_NewRef(Py_None);
    if (b_mse == NULL || b_mx == NULL || b_y == NULL || b_yd == NULL || b_u == NULL) {
        Py_XDECREF(b_mse); Py_XDECREF(b_mx); Py_XDECREF(b_y); Py_XDECREF(b_yd); Py_XDECREF(b_u);
        PyMem_RawFree(t);
        return NULL;
    }
    track_buffers_t bufs = { (double *)PyByteArray_AS_STRING(b_mse), (double *)PyByteArray_AS_STRING(b_mx),
                             NULL, NULL, NULL, row, 0 };
    if (trace) {
        bufs.y_tr = (double *)PyByteArray_AS_STRING(b_y);
        bufs.yd_tr = (double *)PyByteArray_AS_STRING(b_yd);
        bufs.u_tr = (double *)PyByteArray_AS_STRING(b_u);
    }
    /* the loop of navctl-track (sil/plants/tracking_experiment.c), without the GIL */
    const tracking_controller_t ctl = tracking_controller_mfac(t);
    const tracking_sink_t sink = { trace ? track_on_step : NULL, track_on_iteration, &bufs };
    tracking_outcome_t r;
    Py_BEGIN_ALLOW_THREADS
    tracking_experiment_run(&ctl, &job, &sink, &r);
    Py_END_ALLOW_THREADS
    PyMem_RawFree(t);

    char msg[256];
    msg[0] = '\0';
    if (r.tracker_error && r.fail_k <= ts.cfg.K) {
        snprintf(msg, sizeof msg, "iteration %ld step %u: tracker error: %s", r.fail_n, r.fail_k,
                 navctl_status_str(r.err));
    } else if (r.tracker_error) {
        snprintf(msg, sizeof msg, "iteration %ld: %s", r.fail_n, navctl_status_str(r.err));
    } else if (r.diverged) {
        snprintf(msg, sizeof msg, "diverged at iteration %ld step %u: |y| = %g exceeds the limit %g",
                 r.fail_n, r.fail_k, r.fail_y, job.diverge_limit);
    }
    return Py_BuildValue("(ilsNNNNNl)", r.diverged ? 3 : 0, r.n_done, msg, b_mse, b_mx, b_y, b_yd,
                         b_u, bufs.n_rows);
}

/* ------------------------------------------------------------------ planner */

/* Loads a scenario from JSON text, applies the "NAME=VALUE" overrides (a list of str) and
 * the method, and checks it: navctl-plan's order. 1 on success; 0 with ScenarioError set. */
static int scenario_from(PyObject *text, const char *method, PyObject *sets, scenario_t *s)
{
    Py_buffer view;
    char err[512];
    if (PyObject_GetBuffer(text, &view, PyBUF_SIMPLE) != 0) { return 0; }
    bool ok = scenario_parse((const char *)view.buf, (size_t)view.len, s, err, sizeof err);
    PyBuffer_Release(&view);
    if (!ok) {
        raise_status(-1, err, NULL, NAN);
        return 0;
    }
    apf_method_t m;
    if (!scenario_method(method, &m)) {
        scenario_free(s);
        snprintf(err, sizeof err, "method: unknown method '%.100s' (traditional|gnron|conv_vt|exp_vt)", method);
        raise_status((int)NAVCTL_E_P_METHOD, err, "method", NAN);
        return 0;
    }
    if (sets != NULL) {
        const Py_ssize_t n = PyList_GET_SIZE(sets);
        for (Py_ssize_t i = 0; i < n; ++i) {
            const char *a = PyUnicode_AsUTF8(PyList_GET_ITEM(sets, i));
            if (a == NULL) {
                scenario_free(s);
                return 0;
            }
            if (!scenario_set(s, a, err, sizeof err)) {
                scenario_free(s);
                raise_status(-1, err, NULL, NAN);
                return 0;
            }
        }
    }
    s->planner.method = m;
    if (!scenario_check(s, err, sizeof err)) {
        scenario_free(s);
        raise_status(-1, err, NULL, NAN);
        return 0;
    }
    return 1;
}

static const char *run_status_name(apf_run_status_t st)
{
    switch (st) {
    case APF_REACHED: return "reached";
    case APF_STUCK: return "stuck";
    case APF_MAX_STEPS: return "max_steps";
    default: return "moving";
    }
}

/* A number of navctl-plan's JSON: null when not finite. */
static PyObject *json_num(double v)
{
    if (isfinite(v)) { return PyFloat_FromDouble(v); }
    Py_RETURN_NONE;
}

/* The robot's realism options of a dict {seed, noise_sigma, disturbance_sigma, y0_sigma}
 * into *rl; 0 with an exception set on an unknown key or a bad value. */
static int plan_realism_from(PyObject *d, plan_realism_t *rl)
{
    PyObject *key;
    PyObject *val;
    Py_ssize_t pos = 0;
    while (PyDict_Next(d, &pos, &key, &val)) {
        const char *name = PyUnicode_Check(key) ? PyUnicode_AsUTF8(key) : NULL;
        if (name == NULL) {
            if (!PyErr_Occurred()) { PyErr_SetString(PyExc_TypeError, "realism keys are strings"); }
            return 0;
        }
        if (strcmp(name, "seed") == 0) {
            if (PyBool_Check(val) || !PyLong_Check(val)) {
                PyErr_Format(PyExc_TypeError, "seed must be an integer, not %.100s", Py_TYPE(val)->tp_name);
                return 0;
            }
            const unsigned long long sd = PyLong_AsUnsignedLongLong(val);
            if (sd == (unsigned long long)-1 && PyErr_Occurred()) {
                PyErr_Clear();
                raise_status((int)NAVCTL_E_RANGE, "invalid seed (0..2^64-1)", "seed", NAN);
                return 0;
            }
            rl->seed = (uint64_t)sd;
            continue;
        }
        double *slot = strcmp(name, "noise_sigma") == 0 ? &rl->noise_sigma
                     : strcmp(name, "disturbance_sigma") == 0 ? &rl->disturbance_sigma
                     : strcmp(name, "y0_sigma") == 0 ? &rl->y0_sigma : NULL;
        if (slot == NULL) {
            PyErr_Format(PyExc_TypeError, "plan() got an unexpected realism option '%s'", name);
            return 0;
        }
        double v;
        if (!get_real_arg(val, name, &v)) { return 0; }
        if (!isfinite(v) || v < 0.0) {
            char m[96];
            snprintf(m, sizeof m, "invalid %s (finite, >= 0)", name);
            raise_status((int)NAVCTL_E_RANGE, m, name, NAN);
            return 0;
        }
        *slot = v;
    }
    return 1;
}

PyDoc_STRVAR(plan_doc,
"plan(scenario_json: bytes, method: str, sets: list[str], realism: dict = {}) -> dict\n\n"
"The whole plan of navctl-plan: the dict holds its JSON keys ('path' as bytes of doubles,\n"
"n x dim; navctl.Planner.plan turns it into a numpy array).");

static PyObject *core_plan(PyObject *Py_UNUSED(mod), PyObject *args)
{
    PyObject *text;
    const char *method;
    PyObject *sets;
    PyObject *rdict = NULL;
    if (!PyArg_ParseTuple(args, "OsO!|O!:plan", &text, &method, &PyList_Type, &sets,
                          &PyDict_Type, &rdict)) { return NULL; }
    plan_realism_t realism = PLAN_REALISM_OFF;
    if (rdict != NULL && !plan_realism_from(rdict, &realism)) { return NULL; }
    scenario_t s;
    if (!scenario_from(text, method, sets, &s)) { return NULL; }

    /* the plan loop of navctl-plan (sil/sim/plan_run.c), without the GIL */
    plan_result_t pr;
    bool ok;
    Py_BEGIN_ALLOW_THREADS
    ok = plan_run_realism(&s, &realism, &pr);
    Py_END_ALLOW_THREADS
    PyObject *result = NULL;
    if (!ok) {
        char msg[300];
        switch (pr.failure) {
        case PLAN_RUN_E_CONFIG:
            raise_core(pr.err, NAN);
            break;
        case PLAN_RUN_E_PLANNER:
            snprintf(msg, sizeof msg, "planner error at step %ld with %zu sensed sources: %s", pr.err_j,
                     pr.err_nsrc, navctl_status_str(pr.err));
            raise_status((int)pr.err, msg, navctl_status_param(pr.err), NAN);
            break;
        case PLAN_RUN_E_POINT:
            PyErr_SetString(PyExc_MemoryError, "navctl.plan: out of memory or non-finite path point");
            break;
        default:
            PyErr_NoMemory();
            break;
        }
        goto out;
    }
    const pm_result_t r = pr.metrics;
    const size_t dim = (size_t)s.dim;
    PyObject *by_deg = PyDict_New();
    PyObject *vts = PyList_New((Py_ssize_t)pr.nvt);
    PyObject *path = PyByteArray_FromStringAndSize(NULL, (Py_ssize_t)(pr.n * dim * sizeof(double)));
    if (by_deg == NULL || vts == NULL || path == NULL) {
        Py_XDECREF(by_deg); Py_XDECREF(vts); Py_XDECREF(path);
        goto out;
    }
    double *pp = (double *)PyByteArray_AS_STRING(path);
    for (size_t k = 0; k < pr.n; k++) {
        for (size_t i = 0; i < dim; i++) { pp[k * dim + i] = (double)pr.pts[k * 3u + i]; }
    }
    for (int i = 0; i < PM_N_FIXED; i++) {
        char k[16];
        snprintf(k, sizeof k, "%.0f", (double)pm_fixed_deg(i));
        PyObject *v = PyLong_FromLong(r.turns_fixed[i]);
        if (v == NULL || PyDict_SetItemString(by_deg, k, v) != 0) {
            Py_XDECREF(v); Py_DECREF(by_deg); Py_DECREF(vts); Py_DECREF(path);
            goto out;
        }
        Py_DECREF(v);
    }
    for (size_t i = 0; i < pr.nvt; i++) {
        PyObject *v = PyLong_FromLong(pr.vt[i]);
        if (v == NULL) { Py_DECREF(by_deg); Py_DECREF(vts); Py_DECREF(path); goto out; }
        PyList_SET_ITEM(vts, (Py_ssize_t)i, v);
    }
    result = Py_BuildValue("{s:s,s:s,s:s,s:l,s:N,s:N,s:N,s:l,s:N,s:N,s:n,s:N,s:N,s:i}",
                           "scenario", s.name, "method", scenario_method_name(s.planner.method),
                           "status", run_status_name(pr.status), "iterations", r.iterations,
                           "length", json_num((double)r.length), "min_dist", json_num((double)r.min_clear),
                           "turn_deg", json_num((double)s.planner.turn_deg), "turns", r.turns,
                           "turns_by_deg", by_deg, "Q", json_num((double)r.Q),
                           "n_vt", (Py_ssize_t)pr.nvt, "vt_steps", vts, "path", path, "dim", s.dim);
out:
    plan_result_free(&pr);
    scenario_free(&s);
    return result;
}

PyDoc_STRVAR(scenario_info_doc,
"scenario_info(scenario_json: bytes) -> (name, dim)\n\n"
"Loads the scenario as navctl-plan does before --set and --method (structure, types); raises\n"
"ScenarioError with its message.");

static PyObject *core_scenario_info(PyObject *Py_UNUSED(mod), PyObject *text)
{
    Py_buffer view;
    char err[512];
    scenario_t s;
    if (PyObject_GetBuffer(text, &view, PyBUF_SIMPLE) != 0) { return NULL; }
    bool ok = scenario_parse((const char *)view.buf, (size_t)view.len, &s, err, sizeof err);
    PyBuffer_Release(&view);
    if (!ok) { return raise_status(-1, err, NULL, NAN); }
    PyObject *r = Py_BuildValue("(si)", s.name, s.dim);
    scenario_free(&s);
    return r;
}

/* ------------------------------------------------------------------ PlannerSession type */

typedef struct {
    PyObject_HEAD
    scenario_t s;      /* the configured scenario (overrides applied) */
    apf_t planner;
    navctl_real_t (*buf)[3];
    int ready;
} SessionObject;

static void Session_dealloc(SessionObject *self)
{
    scenario_free(&self->s);
    free(self->buf);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static PyObject *Session_new(PyTypeObject *type, PyObject *args, PyObject *kwargs)
{
    PyObject *text;
    const char *method;
    PyObject *sets;
    static char *kw[] = {"scenario_json", "method", "sets", NULL};
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "OsO!:PlannerSession", kw, &text, &method,
                                     &PyList_Type, &sets)) {
        return NULL;
    }
    SessionObject *self = (SessionObject *)type->tp_alloc(type, 0);
    if (self == NULL) { return NULL; }
    if (!scenario_from(text, method, sets, &self->s)) {
        Py_DECREF(self);
        return NULL;
    }
    const size_t cap = self->s.n_points + self->s.n_cyls;
    self->buf = malloc((cap ? cap : 1) * sizeof *self->buf);
    if (self->buf == NULL) {
        Py_DECREF(self);
        return PyErr_NoMemory();
    }
    navctl_status_t st = apf_configure(&self->planner, &self->s.planner);
    if (st == NAVCTL_OK) { st = apf_set_task(&self->planner, self->s.start, self->s.goal); }
    if (st != NAVCTL_OK) {
        Py_DECREF(self);
        return raise_core(st, NAN);
    }
    self->ready = 1;
    return (PyObject *)self;
}

/* Reads a sequence of exactly n reals into out. */
static int read_vec(PyObject *seq, const char *what, size_t n, navctl_real_t *out)
{
    PyObject *f = PySequence_Fast(seq, "a point must be a sequence of numbers");
    if (f == NULL) { return 0; }
    if ((size_t)PySequence_Fast_GET_SIZE(f) != n) {
        PyErr_Format(PyExc_ValueError, "%s must have %zu values", what, n);
        Py_DECREF(f);
        return 0;
    }
    for (size_t i = 0; i < n; ++i) {
        double d;
        if (!get_real_arg(PySequence_Fast_GET_ITEM(f, (Py_ssize_t)i), what, &d)) {
            Py_DECREF(f);
            return 0;
        }
        out[i] = (navctl_real_t)d;
    }
    Py_DECREF(f);
    return 1;
}

static PyObject *vec_tuple(const navctl_real_t *x, int n)
{
    PyObject *t = PyTuple_New(n);
    if (t == NULL) { return NULL; }
    for (int i = 0; i < n; ++i) {
        PyObject *v = PyFloat_FromDouble((double)x[i]);
        if (v == NULL) { Py_DECREF(t); return NULL; }
        PyTuple_SET_ITEM(t, i, v);
    }
    return t;
}

static PyObject *sources_list(navctl_real_t (*buf)[3], size_t n, int dim)
{
    PyObject *l = PyList_New((Py_ssize_t)n);
    if (l == NULL) { return NULL; }
    for (size_t i = 0; i < n; ++i) {
        PyObject *t = vec_tuple(buf[i], dim);
        if (t == NULL) { Py_DECREF(l); return NULL; }
        PyList_SET_ITEM(l, (Py_ssize_t)i, t);
    }
    return l;
}

PyDoc_STRVAR(Session_step_doc,
"step(X, sources=None) -> dict\n\n"
"One pass of the plan loop at X (dim values) with the sources sensed there (sequence of points\n"
"of dim or 3 values, SPEC order); None senses the scenario's own world (as navctl-plan does).\n"
"Returns apf_step's output: next, status, j, vt_created, vt_active, vt, F.");

static PyObject *Session_step(SessionObject *self, PyObject *args, PyObject *kwargs)
{
    PyObject *xo;
    PyObject *so = Py_None;
    static char *kw[] = {"X", "sources", NULL};
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "O|O:step", kw, &xo, &so)) { return NULL; }
    const int dim = self->s.dim;
    navctl_real_t X[3] = {0, 0, 0};
    if (!read_vec(xo, "X", (size_t)dim, X)) { return NULL; }
    size_t n;
    navctl_real_t (*src)[3] = self->buf;
    navctl_real_t (*own)[3] = NULL;
    if (so == Py_None) {
        n = geom_sense(&self->s, X, self->buf);
    } else {
        PyObject *f = PySequence_Fast(so, "sources must be a sequence of points");
        if (f == NULL) { return NULL; }
        n = (size_t)PySequence_Fast_GET_SIZE(f);
        own = malloc((n ? n : 1) * sizeof *own);
        if (own == NULL) { Py_DECREF(f); return PyErr_NoMemory(); }
        for (size_t i = 0; i < n; ++i) {
            PyObject *p = PySequence_Fast_GET_ITEM(f, (Py_ssize_t)i);
            own[i][2] = 0;
            Py_ssize_t len = PySequence_Check(p) ? PySequence_Size(p) : -1;
            if (len < 0) { PyErr_Clear(); }
            size_t want = (len == 3) ? 3u : (size_t)dim;
            if (!read_vec(p, "a source", want, own[i])) {
                free(own);
                Py_DECREF(f);
                return NULL;
            }
        }
        Py_DECREF(f);
        src = own;
    }
    apf_step_out_t o;
    navctl_status_t st = apf_step(&self->planner, X, (const navctl_real_t (*)[3])src, n, &o);
    free(own);
    if (st != NAVCTL_OK) { return raise_core(st, NAN); }
    return Py_BuildValue("{s:N,s:s,s:l,s:O,s:O,s:N,s:N}", "next", vec_tuple(o.next, dim),
                         "status", run_status_name(o.status), "j", o.j,
                         "vt_created", o.vt_created ? Py_True : Py_False,
                         "vt_active", o.vt_active ? Py_True : Py_False,
                         "vt", vec_tuple(o.vt, dim), "F", vec_tuple(o.F, dim));
}

static PyObject *Session_sense(SessionObject *self, PyObject *xo)
{
    navctl_real_t X[3] = {0, 0, 0};
    if (!read_vec(xo, "X", (size_t)self->s.dim, X)) { return NULL; }
    size_t n = geom_sense(&self->s, X, self->buf);
    return sources_list(self->buf, n, 3);
}

static PyObject *Session_clearance(SessionObject *self, PyObject *xo)
{
    navctl_real_t X[3] = {0, 0, 0};
    if (!read_vec(xo, "X", (size_t)self->s.dim, X)) { return NULL; }
    return PyFloat_FromDouble((double)geom_clearance(&self->s, X));
}

static PyObject *Session_reset(SessionObject *self, PyObject *Py_UNUSED(ignored))
{
    navctl_status_t st = apf_reset(&self->planner);
    if (st != NAVCTL_OK) { return raise_core(st, NAN); }
    Py_RETURN_NONE;
}

static PyObject *Session_get_info(SessionObject *self, void *Py_UNUSED(c))
{
    const apf_config_t *c = &self->planner.cfg;
    return Py_BuildValue("{s:s,s:i,s:N,s:N,s:s,s:d,s:d,s:d,s:d,s:l,s:d,s:d,s:d,s:d,s:d,s:s,s:d,s:d,"
                         "s:d,s:d,s:l}",
                         "name", self->s.name, "dim", self->s.dim,
                         "start", vec_tuple(self->s.start, self->s.dim),
                         "goal", vec_tuple(self->s.goal, self->s.dim),
                         "method", scenario_method_name(c->method), "kappa", (double)c->kappa,
                         "beta", (double)c->beta, "Po", (double)c->Po, "step", (double)c->step,
                         "J", c->J, "alpha", (double)c->alpha, "d", (double)c->d, "n", (double)c->n,
                         "lm_ratio", (double)c->lm_ratio, "lm_cos", (double)c->lm_cos,
                         "vt_side", c->vt_side == APF_SIDE_CW ? "cw" : "ccw",
                         "vt_turn_deg", (double)c->vt_turn_deg, "vt_timeout", (double)c->vt_timeout,
                         "goal_tol", (double)c->goal_tol, "turn_deg", (double)c->turn_deg,
                         "j", self->planner.j);
}

static PyMethodDef Session_methods[] = {
    {"step", (PyCFunction)(void (*)(void))Session_step, METH_VARARGS | METH_KEYWORDS, Session_step_doc},
    {"sense", (PyCFunction)Session_sense, METH_O,
     "sense(X) -> list of sources within Po of X in SPEC order (the scenario's world)"},
    {"clearance", (PyCFunction)Session_clearance, METH_O,
     "clearance(X) -> the world clearance at X (points and cylinders, +inf without obstacles)"},
    {"reset", (PyCFunction)Session_reset, METH_NOARGS, "reset() restarts the plan (j = 0)"},
    {NULL, NULL, 0, NULL},
};

static PyGetSetDef Session_getset[] = {
    {"info", (getter)Session_get_info, NULL, "the scenario and the resolved planner parameters", NULL},
    {NULL, NULL, NULL, NULL, NULL},
};

static PyTypeObject SessionType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "navctl." MOD_NAME ".PlannerSession",
    .tp_basicsize = sizeof(SessionObject),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "PlannerSession(scenario_json, method, sets): the planner one pass at a time "
              "(navctl.Planner.session() makes one).",
    .tp_new = Session_new,
    .tp_dealloc = (destructor)Session_dealloc,
    .tp_methods = Session_methods,
    .tp_getset = Session_getset,
};

/* ------------------------------------------------------------------ module */

static PyMethodDef module_methods[] = {
    {"track", core_track, METH_VARARGS, track_doc},
    {"plan", core_plan, METH_VARARGS, plan_doc},
    {"scenario_info", core_scenario_info, METH_O, scenario_info_doc},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module_def = {
    PyModuleDef_HEAD_INIT,
    .m_name = "navctl." MOD_NAME,
    .m_doc = "firmware/core bound to Python (" REAL_NAME " build); use the navctl package.",
    .m_size = -1,
    .m_methods = module_methods,
};

PyMODINIT_FUNC MOD_INIT(void)
{
    PyObject *errors = PyImport_ImportModule("navctl._errors");
    if (errors == NULL) { return NULL; }
    g_make_error = PyObject_GetAttrString(errors, "make_error");
    Py_DECREF(errors);
    if (g_make_error == NULL) { return NULL; }
    if (PyType_Ready(&TrackerType) < 0 || PyType_Ready(&SessionType) < 0) { return NULL; }
    PyObject *m = PyModule_Create(&module_def);
    if (m == NULL) { return NULL; }
    if (PyModule_AddObjectRef(m, "Tracker", (PyObject *)&TrackerType) < 0 ||
        PyModule_AddObjectRef(m, "PlannerSession", (PyObject *)&SessionType) < 0 ||
        PyModule_AddStringConstant(m, "REAL", REAL_NAME) < 0 ||
        PyModule_AddIntConstant(m, "K_CAPACITY", (long)MFAC_K_CAPACITY) < 0 ||
        PyModule_AddIntConstant(m, "APF_SOURCE_CAPACITY", (long)APF_SOURCE_CAPACITY) < 0 ||
        PyModule_AddStringConstant(m, "CORE_VERSION", NAVCTL_VERSION) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
