"""Column layout of the arrays the compiled kernel reads and writes.

The kernel takes every per-sample constant as one row of a float array ``P`` and writes
every per-sample result into one row of ``O``; the names here are the column numbers. They
are plain module constants so that numba freezes them into the compiled code.
"""


def _columns(names: str, start: int = 0) -> dict[str, int]:
    return {name: start + i for i, name in enumerate(names.split())}


# --- P: per-sample constants (float64) -----------------------------------------------
_P = _columns(
    """
    FORCE_BALANCE NONLINEAR M1 M2 M3 KR F0 K_LINEAR K_FACTOR G0
    GAS_UNITS GAS_PRESSURE ROD_VOLUME ROD_AREA REAR_PRESSURE REAR_VOLUME REAR_AREA EXPONENT
    STROKE_LOW STROKE_HIGH LIMIT_DOWN LIMIT_UP
    W1 W2 W3 DRAG FRICTION_SIGN FRONTAL_SIGN
    VALVE VALVE_DELAY VALVE_RAMP VALVE_BOTH
    HEAVE_TABLE HEAVE_ROW MUD_ROW BORE_SHARE
    U1 U2 U3 V1 V2 V3 ELONGATION T_START
    ACTIVE_FRACTION UNITS ACTIVE_UNITS
    TRIGGER TRIGGER_LEVEL END_STATE END_DELAY RECOIL_WINDOW
    ISO_STIFFNESS ACC_VOLUME LOCK_LOW LOCK_HIGH
    LMRP_MASS LMRP_WEIGHT END_PERIOD
    """
)
globals().update(_P)
N_P = len(_P)

# trigger kinds (P[TRIGGER]) and end states (P[END_STATE]), model-spec-rig R3.1, R3.3
TRIGGER_EDS, TRIGGER_VELOCITY, TRIGGER_STROKE = 0, 1, 2
END_NONE, END_ISOLATE, END_LOCK = 0, 1, 2

# tensioner modes (R3, R9: the values of the tensioner_mode series); CLAMPED is the
# connected pre-release interval of a negative delay (R3.1), reported as FREE
MODE_FREE, MODE_ISOLATED, MODE_LOCKED, MODE_SLIP_UP, MODE_SLIP_DOWN, MODE_CLAMPED = range(6)

# --- O: per-sample results (float64) -------------------------------------------------
_O = _columns(
    """
    MAX_CLEARANCE TIME_MAX_CLEARANCE MIN_CLEARANCE TIME_MIN_CLEARANCE
    MAX_XP TIME_MAX_XP MIN_XP TIME_MIN_XP MAX_V3 TIME_MAX_V3 MIN_V3 TIME_MIN_V3
    MAX_X0 TIME_MAX_X0 MIN_X0 TIME_MIN_X0 MAX_DX0 TIME_MAX_DX0 MIN_DX0 TIME_MIN_DX0
    MAX_FORCE TIME_MAX_FORCE MIN_DEMAND TIME_MIN_DEMAND
    MIN_T1 TIME_MIN_T1 MIN_T2 TIME_MIN_T2
    W_MIN_CLEARANCE W_TIME_MIN_CLEARANCE W_MIN_XP W_TIME_MIN_XP
    W_MAX_V3 W_TIME_MAX_V3 W_MAX_V1 W_TIME_MAX_V1
    W_MAX_UNIT_FORCE W_TIME_MAX_UNIT_FORCE W_MIN_DEMAND W_TIME_MIN_DEMAND
    W_MIN_T1 W_TIME_MIN_T1 W_MIN_T2 W_TIME_MIN_T2 W_MIN_TL W_TIME_MIN_TL
    W_END_CLEARANCE
    ENERGY END_MEAN_XP
    TIME_FALL TIME_RECONTACT RECONTACT_SLOPE
    TIME_ARRIVAL ARRIVAL_SLOPE ARRIVAL_UP TIME_TOP_ARRIVAL
    TIME_TRIGGER TIME_CLOSURE TIME_ISOLATION XP_ISOLATION
    TIME_LOCK XP_LOCK XP_LOCK_LAST LOCK_SLIPS MODE_AT_WINDOW
    RELEASE_TENSION CONNECTED_FORCE XP_RELEASE
    FINAL_CLEARANCE STATUS STEPS REJECTED
    """
)
globals().update(_O)
N_O = len(_O)

# --- status codes ----------------------------------------------------------------------
STATUS_OK = 0
STATUS_STEP_CAP = 1  # more accepted steps than the cap
STATUS_STEP_UNDERFLOW = 2  # the step control needed a step below the smallest allowed
STATUS_NON_FINITE = 3  # the state became inf or NaN

# --- time series (S[sample, series, time]) ---------------------------------------------
_S = _columns(
    """
    S_CLEARANCE S_XP S_MUD_LENGTH S_MUD_VELOCITY S_WALL_FRICTION
    S_U1 S_U2 S_U3 S_V1 S_V2 S_V3 S_HEAVE S_FORCE S_DEMAND S_T1 S_T2 S_TL S_MODE S_VALVE
    """
)
globals().update(_S)
N_S = len(_S)

# --- mud table (per column, node, field) ------------------------------------------------
MUD_FRICTION, MUD_FRONTAL = 0, 1  # Ff, Fend [N]
MUD_CONTENTS_1, MUD_CONTENTS_2 = 2, 3  # A·Δp at L/3 and 2L/3 [N]
MUD_LENGTH, MUD_VELOCITY = 4, 5  # Lm [m], v [m/s] (downward)
N_MUD = 6

# --- heave table (per row, node, field): x0, dx0/dt, d²x0/dt² ----------------------------
N_HEAVE = 3
