/* runtime.c: main of a standalone gpc controller — one JSON object per line on stdin, one
 * answer line on stdout: `[left, right]` wheel speeds, or `[v, omega]` with --drive twist, or
 * the controller's description for {"describe": true}. Embedded in gpc (src/compile/runtime.c);
 * the protocol is documented in docs/compile.md and in `controller --help`. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "controller.h"
#include "gpc_config.h"

/* A line longer than this is reported as bad rather than buffered. */
#define MAX_LINE ((size_t)64 << 20)
/* Nesting limit for skipped values, so a hostile line cannot exhaust the stack. */
#define MAX_DEPTH 64

static const char *prog = "controller";

static void format_number(char *out, size_t cap, double x);

/* Numbers for --help, in the shortest form that reads back exactly (as the answers are). */
static const char *num_text(double x) {
    static char pool[16][40];
    static int next;
    char *b = pool[next++ % 16];
    format_number(b, sizeof pool[0], x);
    return b;
}

static void help(void) {
    printf(
        "%s: a gpc controller compiled to native code%s%s by gpc %s.\n"
        "\n"
        "Usage: %s [--help | --version] < inputs.jsonl > answers.jsonl\n"
        "\n"
        "Reads one JSON object per line on stdin and writes, for each, one line on stdout:\n",
        prog, GPC__SOURCE[0] ? " from " : "", GPC__SOURCE, GPC__VERSION, prog);
    if (GPC_DRIVE_TWIST)
        printf(
            "[v, omega], the forward speed in m/s and the yaw rate in rad/s (counter-clockwise\n"
            "positive), as ROS cmd_vel takes them: the wheel speeds after the simulator's output\n"
            "rule (NaN becomes 0, each wheel is clamped to +-%s rad/s), converted with\n"
            "v = r (left + right) / 2 and omega = r (right - left) / axle.\n",
            num_text(GPC_MAX_WHEEL_SPEED));
    else
        printf(
            "[left, right], the wheel speeds in rad/s after the simulator's output rule (NaN\n"
            "becomes 0, each wheel is clamped to +-%s rad/s).\n",
            num_text(GPC_MAX_WHEEL_SPEED));
    printf(
        "\n"
        "The robot (embedded; gpc compile --robot sets it):\n"
        "  wheel radius r = %s m, axle = %s m (between the wheels), body radius %s m\n"
        "  max wheel speed %s rad/s\n"
        "  v_max = %s m/s (both wheels at the maximum)\n"
        "  omega_max = %s rad/s (the wheels at opposite maxima)\n"
        "  so |v| <= v_max, |omega| <= omega_max, and |v|/v_max + |omega|/omega_max <= 1\n"
        "A driver that limits speeds must allow these, or it changes what the controller does.\n"
        "The line {\"describe\": true} is answered with one line of JSON giving all of this\n"
        "(robot, limits, scan layout, output kind); see docs/compile.md.\n"
        "\n",
        num_text(GPC_WHEEL_RADIUS), num_text(GPC_AXLE_LENGTH), num_text(GPC_BODY_RADIUS),
        num_text(GPC_MAX_WHEEL_SPEED), num_text(GPC_MAX_V), num_text(GPC_MAX_OMEGA));
    printf(
        "Fields of an input line (the robot frame: x forward, y left, metres):\n"
        "  wheels     [l, r]  the previous command: the wheel speeds commanded at the last step,\n"
        "             after the output rule, rad/s ([0, 0] at the start) (in1)\n"
        "  twist      [v, omega]  instead of wheels: the previous command as m/s, rad/s (a\n"
        "             --drive twist controller's last answer), converted to wheel speeds\n"
        "  goal       [x, y] or [x, y, z]  the goal (in2; z defaults to 0)\n"
        "  goal_tan   optional: in3 (a number or [number]), default -tan(atan2(y, x))\n"
        "  goal_dist  optional: in4 (a number or [number]), default hypot(x, y)\n"
        "  scan       %d laser ranges in metres (in9, taken as given)\n"
        "  scan_order optional: \"left_to_right\" (default) or \"ccw\"\n"
        "  dt         optional: seconds since the last step (default %s); times ifGrDelay\n"
        "  reset      optional: true clears the controller's state before this line\n"
        "Scan order: scan[0] is the leftmost beam (+120 deg) and scan[%d] the rightmost (-120 deg),\n"
        "i.e. clockwise; a counter-clockwise scan (ROS LaserScan, IR-SIM, angle_min = -120 deg\n"
        "first) must say \"scan_order\": \"ccw\" (it is then reversed) or come as ranges, below.\n"
        "Instead of scan, a ROS sensor_msgs/LaserScan: ranges (counter-clockwise, i.e. right to\n"
        "left), angle_min, angle_max (radians), and optionally angle_increment, range_min,\n"
        "range_max. Each of the %d beams (angles +120 deg down to -120 deg) reads the ROS beam\n"
        "nearest in angle; a beam more than half an increment outside the scan reads %s. NaN,\n"
        "+inf, null, negative values and values outside [range_min, range_max] read %s\n"
        "(no return); -inf (too close, REP 117) reads range_min or 0; others are capped at %s.\n"
        "Numbers are JSON numbers or the strings \"NaN\", \"inf\", \"-inf\". Other fields are\n"
        "ignored, so whole ROS messages may be passed.\n"
        "\n"
        "State (ifGrDelay timers) carries from line to line. An empty line or {\"reset\": true}\n"
        "alone resets it and prints nothing.\n"
        "\n"
        "A bad line (not JSON, a missing field, a wrong length, a non-number) prints null on\n"
        "stdout, so output lines still pair with input lines, and a message with its line number\n"
        "on stderr; the state is left as it was. Output numbers print in the shortest form that\n"
        "reads back exactly. Exit status: 0, or 1 if any line was bad, 2 on a usage or I/O\n"
        "error.\n",
        GPC_SCAN_BEAMS, num_text(GPC_DEFAULT_DT), GPC_SCAN_BEAMS - 1, GPC_SCAN_BEAMS,
        num_text(GPC_LASER_RANGE), num_text(GPC_LASER_RANGE), num_text(GPC_LASER_RANGE));
}

/* ---- reading lines --------------------------------------------------------------------- */

typedef struct {
    char *buf;
    size_t cap, start, end, scanned;
    int eof;
} Reader;

/* The next line, NUL-terminated, without its newline (or \r\n). Returns 1 with a line, 0 at
 * the end of input, -1 on a read error or when out of memory, -2 when stdout cannot be
 * written. *too_long is set for a line over
 * MAX_LINE, whose text is dropped. stdout is flushed only before blocking on input, so a
 * request/response peer gets its answer at once and a bulk pipe is not slowed by flushes. */
static int next_line(Reader *r, char **line, size_t *len, int *too_long) {
    *too_long = 0;
    for (;;) {
        char *nl = r->end > r->scanned ? memchr(r->buf + r->scanned, '\n', r->end - r->scanned)
                                       : NULL;
        if (nl || (r->eof && (r->start < r->end || *too_long))) {
            char *s = r->buf + r->start;
            size_t n = nl ? (size_t)(nl - s) : r->end - r->start;
            s[n] = '\0';
            r->start = nl ? (size_t)(nl - r->buf) + 1 : r->end;
            r->scanned = r->start;
            if (n > 0 && s[n - 1] == '\r') s[--n] = '\0';
            *line = s;
            *len = n;
            return 1;
        }
        r->scanned = r->end;
        if (r->eof) return 0;
        if (r->start > 0) {
            memmove(r->buf, r->buf + r->start, r->end - r->start);
            r->end -= r->start;
            r->scanned -= r->start;
            r->start = 0;
        }
        if (r->end >= MAX_LINE) {
            *too_long = 1;
            r->end = r->scanned = 0;
        }
        if (r->cap - r->end < 65536 + 1) {
            size_t cap = r->cap ? 2 * r->cap : 1 << 17;
            char *b = realloc(r->buf, cap);
            if (!b) return -1;
            r->buf = b;
            r->cap = cap;
        }
        /* Answers go out before the controller waits for more input; -2: stdout failed. */
        if (fflush(stdout) != 0) return -2;
        /* One byte stays free for the terminating NUL. */
        ssize_t got = read(0, r->buf + r->end, r->cap - r->end - 1);
        if (got < 0) {
            if (errno == EINTR) continue;
            return -1;
        }
        if (got == 0)
            r->eof = 1;
        else
            r->end += (size_t)got;
    }
}

/* ---- JSON ------------------------------------------------------------------------------- */

typedef struct {
    char *begin, *p, *end; /* *end is the line's NUL */
    char err[300];
} Parser;

static int fail(Parser *ps, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(ps->err, sizeof ps->err, fmt, ap);
    va_end(ap);
    return -1;
}

static int syntax(Parser *ps, const char *what) {
    return fail(ps, "not JSON: %s at column %zu", what, (size_t)(ps->p - ps->begin) + 1);
}

static void ws(Parser *ps) {
    while (ps->p < ps->end &&
           (*ps->p == ' ' || *ps->p == '\t' || *ps->p == '\n' || *ps->p == '\r'))
        ps->p++;
}

static int is_digit(char c) { return c >= '0' && c <= '9'; }

static int hex4(const char *s, unsigned *v) {
    *v = 0;
    for (int i = 0; i < 4; i++) {
        char c = s[i];
        unsigned d;
        if (c >= '0' && c <= '9') d = (unsigned)(c - '0');
        else if (c >= 'a' && c <= 'f') d = (unsigned)(c - 'a' + 10);
        else if (c >= 'A' && c <= 'F') d = (unsigned)(c - 'A' + 10);
        else return 0;
        *v = *v * 16 + d;
    }
    return 1;
}

/* A JSON string at ps->p. Its decoded bytes go to out (at most cap - 1, NUL-terminated; cap may
 * be 0 to skip); *len receives the full decoded length. Returns 0 or -1. */
static int string(Parser *ps, char *out, size_t cap, size_t *len) {
    size_t n = 0;
    ps->p++; /* the opening quote */
#define PUT(b)                                            \
    do {                                                  \
        if (n + 1 < cap) out[n] = (char)(b);              \
        n++;                                              \
    } while (0)
    for (;;) {
        if (ps->p >= ps->end) return syntax(ps, "unterminated string");
        unsigned char c = (unsigned char)*ps->p;
        if (c == '"') break;
        if (c < 0x20) return syntax(ps, "control character in a string");
        ps->p++;
        if (c != '\\') {
            PUT(c);
            continue;
        }
        if (ps->p >= ps->end) return syntax(ps, "unterminated string");
        char e = *ps->p++;
        switch (e) {
        case '"': PUT('"'); break;
        case '\\': PUT('\\'); break;
        case '/': PUT('/'); break;
        case 'b': PUT('\b'); break;
        case 'f': PUT('\f'); break;
        case 'n': PUT('\n'); break;
        case 'r': PUT('\r'); break;
        case 't': PUT('\t'); break;
        case 'u': {
            unsigned u;
            if (ps->end - ps->p < 4 || !hex4(ps->p, &u)) return syntax(ps, "bad \\u escape");
            ps->p += 4;
            /* UTF-8 of the code unit; surrogates are kept as units, as only ASCII keys and
             * values matter here. */
            if (u < 0x80) {
                PUT(u);
            } else if (u < 0x800) {
                PUT(0xc0 | (u >> 6));
                PUT(0x80 | (u & 0x3f));
            } else {
                PUT(0xe0 | (u >> 12));
                PUT(0x80 | ((u >> 6) & 0x3f));
                PUT(0x80 | (u & 0x3f));
            }
            break;
        }
        default: ps->p--; return syntax(ps, "bad escape in a string");
        }
    }
#undef PUT
    ps->p++; /* the closing quote */
    if (cap) out[n < cap ? n : cap - 1] = '\0';
    *len = n;
    return 0;
}

/* A JSON number at ps->p, checked against the JSON grammar and read with strtod (correctly
 * rounded, like Rust's parser). Returns 1 with *d, 0 if no number starts here, -1 on a
 * malformed number. */
static int number(Parser *ps, double *d) {
    char *q = ps->p;
    if (q < ps->end && *q == '-') q++;
    if (q < ps->end && *q == '0') {
        q++;
    } else if (q < ps->end && *q >= '1' && *q <= '9') {
        while (q < ps->end && is_digit(*q)) q++;
    } else {
        return q == ps->p ? 0 : syntax(ps, "malformed number");
    }
    if (q < ps->end && *q == '.') {
        q++;
        if (!(q < ps->end && is_digit(*q))) return syntax(ps, "malformed number");
        while (q < ps->end && is_digit(*q)) q++;
    }
    if (q < ps->end && (*q == 'e' || *q == 'E')) {
        q++;
        if (q < ps->end && (*q == '+' || *q == '-')) q++;
        if (!(q < ps->end && is_digit(*q))) return syntax(ps, "malformed number");
        while (q < ps->end && is_digit(*q)) q++;
    }
    /* Terminate the token in place for strtod (the line is ours and NUL-terminated). */
    char saved = *q;
    *q = '\0';
    *d = strtod(ps->p, NULL);
    *q = saved;
    ps->p = q;
    return 1;
}

static int literal(Parser *ps, const char *word) {
    size_t n = strlen(word);
    if ((size_t)(ps->end - ps->p) >= n && memcmp(ps->p, word, n) == 0) {
        ps->p += n;
        return 1;
    }
    return 0;
}

/* Skips any JSON value (checking its syntax). Returns 0 or -1. */
static int skip(Parser *ps, int depth) {
    size_t len;
    double d;
    ws(ps);
    if (ps->p >= ps->end) return syntax(ps, "a value is missing");
    if (depth > MAX_DEPTH) return syntax(ps, "nesting too deep");
    char c = *ps->p;
    if (c == '{' || c == '[') {
        char close = c == '{' ? '}' : ']';
        ps->p++;
        ws(ps);
        if (ps->p < ps->end && *ps->p == close) {
            ps->p++;
            return 0;
        }
        for (;;) {
            if (c == '{') {
                ws(ps);
                if (ps->p >= ps->end || *ps->p != '"') return syntax(ps, "expected a key");
                if (string(ps, NULL, 0, &len) < 0) return -1;
                ws(ps);
                if (ps->p >= ps->end || *ps->p != ':') return syntax(ps, "expected ':'");
                ps->p++;
            }
            if (skip(ps, depth + 1) < 0) return -1;
            ws(ps);
            if (ps->p < ps->end && *ps->p == ',') {
                ps->p++;
            } else if (ps->p < ps->end && *ps->p == close) {
                ps->p++;
                return 0;
            } else {
                return syntax(ps, c == '{' ? "expected ',' or '}'" : "expected ',' or ']'");
            }
        }
    }
    if (c == '"') return string(ps, NULL, 0, &len);
    if (literal(ps, "true") || literal(ps, "false") || literal(ps, "null")) return 0;
    int r = number(ps, &d);
    if (r == 0) return syntax(ps, "unexpected character");
    return r < 0 ? -1 : 0;
}

/* A number: a JSON number or the string "NaN", "inf" or "-inf" (what gpc prints for values
 * JSON lacks); null reads NaN where allow_null. Returns 1 with *d, 0 for another (skipped)
 * value, -1 on a syntax error. */
static int num_value(Parser *ps, double *d, int allow_null) {
    ws(ps);
    if (ps->p < ps->end && *ps->p == '"') {
        char s[16];
        size_t len;
        if (string(ps, s, sizeof s, &len) < 0) return -1;
        if (len >= sizeof s) return 0;
        if (!strcmp(s, "NaN") || !strcmp(s, "nan")) *d = NAN;
        else if (!strcmp(s, "inf") || !strcmp(s, "+inf") || !strcmp(s, "Infinity")) *d = INFINITY;
        else if (!strcmp(s, "-inf") || !strcmp(s, "-Infinity")) *d = -INFINITY;
        else return 0;
        return 1;
    }
    if (allow_null && literal(ps, "null")) {
        *d = NAN;
        return 1;
    }
    int r = number(ps, d);
    if (r != 0) return r;
    return skip(ps, 0) < 0 ? -1 : 0;
}

typedef struct {
    double *v;
    size_t n, cap;
} Vec;

/* An array of numbers for `field`. Values go to dst[0..cap) and, if vec, are appended to it;
 * values past cap are checked but not stored. Returns the array's length or -1. */
static long num_array(Parser *ps, const char *field, double *dst, size_t cap, Vec *vec,
                      int allow_null, const char *expected) {
    ws(ps);
    if (ps->p >= ps->end || *ps->p != '[') {
        if (skip(ps, 0) < 0) return -1;
        return fail(ps, "field \"%s\": expected an array of %s", field, expected);
    }
    ps->p++;
    ws(ps);
    long n = 0;
    if (ps->p < ps->end && *ps->p == ']') {
        ps->p++;
        return 0;
    }
    for (;;) {
        double d;
        int r = num_value(ps, &d, allow_null);
        if (r < 0) return -1;
        if (r == 0)
            return fail(ps,
                        "field \"%s\"[%ld]: not a number (NaN and infinities are the strings "
                        "\"NaN\", \"inf\", \"-inf\")",
                        field, n);
        if ((size_t)n < cap) dst[n] = d;
        if (vec) {
            if (vec->n == vec->cap) {
                size_t c = vec->cap ? 2 * vec->cap : 1024;
                double *v = realloc(vec->v, c * sizeof *v);
                if (!v) return fail(ps, "field \"%s\": out of memory", field);
                vec->v = v;
                vec->cap = c;
            }
            vec->v[vec->n++] = d;
        }
        n++;
        ws(ps);
        if (ps->p < ps->end && *ps->p == ',') {
            ps->p++;
        } else if (ps->p < ps->end && *ps->p == ']') {
            ps->p++;
            return n;
        } else {
            return syntax(ps, "expected ',' or ']'");
        }
    }
}

/* ---- one input line --------------------------------------------------------------------- */

enum {
    F_WHEELS, F_GOAL, F_GOAL_TAN, F_GOAL_DIST, F_SCAN, F_DT, F_RESET, F_RANGES, F_ANGLE_MIN,
    F_ANGLE_MAX, F_ANGLE_INC, F_RANGE_MIN, F_RANGE_MAX, F_TWIST, F_SCAN_ORDER, F_DESCRIBE,
    F_COUNT
};

static const char *const FIELD_NAMES[F_COUNT] = {
    "wheels", "goal", "goal_tan", "goal_dist", "scan", "dt", "reset", "ranges", "angle_min",
    "angle_max", "angle_increment", "range_min", "range_max", "twist", "scan_order", "describe",
};

typedef struct {
    int has[F_COUNT];
    double wheels[2], twist[2], goal[3], scan[GPC_SCAN_BEAMS];
    long goal_n;
    double num[F_COUNT]; /* the single-number fields */
    int reset, describe;
    int ccw; /* scan_order "ccw": scan is right to left */
    Vec ranges;
} Fields;

/* A field whose value is true or false (reset, describe). Returns 0 or -1. */
static int boolean(Parser *ps, const char *key, int *out) {
    ws(ps);
    if (literal(ps, "true")) {
        *out = 1;
    } else if (literal(ps, "false")) {
        *out = 0;
    } else {
        if (skip(ps, 0) < 0) return -1;
        return fail(ps, "field \"%s\": expected true or false", key);
    }
    return 0;
}

/* Parses one line into f. Returns 0 or -1 with the message in ps->err. */
static int parse_line(Parser *ps, Fields *f) {
    memset(f->has, 0, sizeof f->has);
    f->reset = 0;
    f->describe = 0;
    f->ccw = 0;
    f->ranges.n = 0;
    ws(ps);
    if (ps->p >= ps->end || *ps->p != '{') return syntax(ps, "expected an object '{'");
    ps->p++;
    ws(ps);
    if (ps->p < ps->end && *ps->p == '}') {
        ps->p++;
    } else {
        for (;;) {
            char key[32];
            size_t len;
            ws(ps);
            if (ps->p >= ps->end || *ps->p != '"') return syntax(ps, "expected a key");
            if (string(ps, key, sizeof key, &len) < 0) return -1;
            ws(ps);
            if (ps->p >= ps->end || *ps->p != ':') return syntax(ps, "expected ':'");
            ps->p++;
            int k = F_COUNT;
            if (len < sizeof key)
                for (k = 0; k < F_COUNT && strcmp(key, FIELD_NAMES[k]); k++) {}
            if (k < F_COUNT && f->has[k]) return fail(ps, "field \"%s\" given twice", key);
            long n;
            switch (k) {
            case F_COUNT:
                if (skip(ps, 0) < 0) return -1;
                break;
            case F_WHEELS:
            case F_TWIST:
                n = num_array(ps, key, k == F_WHEELS ? f->wheels : f->twist, 2, NULL, 0,
                              "2 numbers");
                if (n < 0) return -1;
                if (n != 2) return fail(ps, "field \"%s\": expected 2 numbers, got %ld", key, n);
                break;
            case F_SCAN_ORDER: {
                char order[16];
                ws(ps);
                if (ps->p >= ps->end || *ps->p != '"') {
                    if (skip(ps, 0) < 0) return -1;
                    return fail(ps, "field \"scan_order\": expected \"left_to_right\" or \"ccw\"");
                }
                if (string(ps, order, sizeof order, &len) < 0) return -1;
                if (len < sizeof order && !strcmp(order, "left_to_right"))
                    f->ccw = 0;
                else if (len < sizeof order && !strcmp(order, "ccw"))
                    f->ccw = 1;
                else
                    return fail(ps, "field \"scan_order\": expected \"left_to_right\" or \"ccw\"");
                break;
            }
            case F_DESCRIBE:
                if (boolean(ps, key, &f->describe) < 0) return -1;
                break;
            case F_GOAL:
                n = num_array(ps, key, f->goal, 3, NULL, 0, "2 or 3 numbers");
                if (n < 0) return -1;
                if (n != 2 && n != 3)
                    return fail(ps, "field \"goal\": expected 2 or 3 numbers, got %ld", n);
                f->goal_n = n;
                break;
            case F_SCAN:
                n = num_array(ps, key, f->scan, GPC_SCAN_BEAMS, NULL, 0, "680 numbers");
                if (n < 0) return -1;
                if (n != GPC_SCAN_BEAMS)
                    return fail(ps, "field \"scan\": expected %d numbers, got %ld",
                                GPC_SCAN_BEAMS, n);
                break;
            case F_RANGES:
                n = num_array(ps, key, NULL, 0, &f->ranges, 1, "numbers");
                if (n < 0) return -1;
                if (n == 0) return fail(ps, "field \"ranges\": the scan is empty");
                break;
            case F_RESET:
                if (boolean(ps, key, &f->reset) < 0) return -1;
                break;
            case F_GOAL_TAN:
            case F_GOAL_DIST:
                ws(ps);
                /* in3 and in4 are one-element vectors in gpc eval's input format: accept
                   [v] as well as v, so the same JSON drives both. */
                if (ps->p < ps->end && *ps->p == '[') {
                    n = num_array(ps, key, &f->num[k], 1, NULL, 0, "1 number");
                    if (n < 0) return -1;
                    if (n != 1) return fail(ps, "field \"%s\": expected 1 number, got %ld", key, n);
                    break;
                }
                /* fall through */
            default: {
                int r = num_value(ps, &f->num[k], 0);
                if (r < 0) return -1;
                if (r == 0) return fail(ps, "field \"%s\": not a number", key);
            }
            }
            if (k < F_COUNT) f->has[k] = 1;
            ws(ps);
            if (ps->p < ps->end && *ps->p == ',') {
                ps->p++;
            } else if (ps->p < ps->end && *ps->p == '}') {
                ps->p++;
                break;
            } else {
                return syntax(ps, "expected ',' or '}'");
            }
        }
    }
    ws(ps);
    if (ps->p != ps->end) return syntax(ps, "unexpected text after the object");
    return 0;
}

/* The ROS scan resampled onto the 680 beams (see --help). Returns 0 or -1. */
static int resample(Parser *ps, const Fields *f, double *scan) {
    if (!f->has[F_ANGLE_MIN] || !f->has[F_ANGLE_MAX])
        return fail(ps, "field \"ranges\" needs \"angle_min\" and \"angle_max\"");
    double amin = f->num[F_ANGLE_MIN], amax = f->num[F_ANGLE_MAX];
    if (!isfinite(amin) || !isfinite(amax))
        return fail(ps, "field \"%s\": must be finite", isfinite(amin) ? "angle_max" : "angle_min");
    size_t n = f->ranges.n;
    double inc;
    if (f->has[F_ANGLE_INC]) {
        inc = f->num[F_ANGLE_INC];
    } else if (n >= 2) {
        inc = (amax - amin) / (double)(n - 1);
    } else {
        return fail(ps, "field \"ranges\": one beam needs \"angle_increment\"");
    }
    if (!isfinite(inc) || inc == 0.0)
        return fail(ps, "field \"angle_increment\": must be finite and non-zero (got %g)", inc);
    double rmin = f->has[F_RANGE_MIN] ? f->num[F_RANGE_MIN] : -INFINITY;
    double rmax = f->has[F_RANGE_MAX] ? f->num[F_RANGE_MAX] : INFINITY;
    for (int j = 0; j < GPC_SCAN_BEAMS; j++) {
        double angle = GPC__HALF_FOV - (double)j * GPC__BEAM_STEP;
        double x = floor((angle - amin) / inc + 0.5);
        double r = GPC_LASER_RANGE;
        if (x >= 0.0 && x <= (double)(n - 1)) {
            double v = f->ranges.v[(size_t)x];
            if (v == -INFINITY)
                r = isfinite(rmin) && rmin > 0.0 ? rmin : 0.0;
            else if (isfinite(v) && v >= 0.0 && v >= rmin && v <= rmax)
                r = v < GPC_LASER_RANGE ? v : GPC_LASER_RANGE;
        }
        if (r > GPC_LASER_RANGE) r = GPC_LASER_RANGE;
        scan[j] = r;
    }
    return 0;
}

enum { LINE_STEP, LINE_RESET, LINE_DESCRIBE };

/* Fills the input buffer from a parsed line. Returns LINE_STEP, LINE_RESET for a reset-only
 * line, LINE_DESCRIBE for {"describe": true}, or -1. */
static int inputs_from(Parser *ps, const Fields *f, double *in, double *dt) {
    int any = 0;
    for (int k = 0; k < F_COUNT; k++) any |= k != F_RESET && k != F_DESCRIBE && f->has[k];
    if (f->describe) {
        if (any || f->has[F_RESET])
            return fail(ps, "\"describe\": true is a line of its own (no other fields)");
        return LINE_DESCRIBE;
    }
    if (f->reset && !any) return LINE_RESET;
    if (f->has[F_WHEELS] && f->has[F_TWIST])
        return fail(ps, "give either \"wheels\" or \"twist\", not both");
    if (!f->has[F_WHEELS] && !f->has[F_TWIST])
        return fail(ps, "missing field \"wheels\" (or \"twist\")");
    if (!f->has[F_GOAL]) return fail(ps, "missing field \"goal\"");
    if (f->has[F_SCAN] && f->has[F_RANGES])
        return fail(ps, "give either \"scan\" or \"ranges\", not both");
    if (!f->has[F_SCAN] && !f->has[F_RANGES])
        return fail(ps, "missing field \"scan\" (or a ROS LaserScan's \"ranges\")");
    /* ROS ranges are counter-clockwise by definition: an order saying otherwise is a mistake. */
    if (f->has[F_RANGES] && f->has[F_SCAN_ORDER] && !f->ccw)
        return fail(ps, "field \"scan_order\": \"ranges\" are counter-clockwise (\"ccw\") by "
                        "definition");
    *dt = GPC_DEFAULT_DT;
    if (f->has[F_DT]) {
        *dt = f->num[F_DT];
        if (!(isfinite(*dt) && *dt >= 0.0))
            return fail(ps, "field \"dt\": must be a non-negative number of seconds");
    }
    if (f->has[F_RANGES]) {
        if (resample(ps, f, in + GPC_IN_SCAN) < 0) return -1;
    } else if (f->ccw) {
        for (int j = 0; j < GPC_SCAN_BEAMS; j++)
            in[GPC_IN_SCAN + j] = f->scan[GPC_SCAN_BEAMS - 1 - j];
    } else {
        memcpy(in + GPC_IN_SCAN, f->scan, sizeof f->scan);
    }
    if (f->has[F_TWIST]) {
        gpc_controller_wheels_for_velocity(f->twist, in + GPC_IN_WHEELS);
    } else {
        in[GPC_IN_WHEELS] = f->wheels[0];
        in[GPC_IN_WHEELS + 1] = f->wheels[1];
    }
    gpc_controller_set_goal(in, f->goal[0], f->goal[1]);
    if (f->goal_n == 3) in[GPC_IN_GOAL_XYZ + 2] = f->goal[2];
    if (f->has[F_GOAL_TAN]) in[GPC_IN_GOAL_TAN] = f->num[F_GOAL_TAN];
    if (f->has[F_GOAL_DIST]) in[GPC_IN_GOAL_DIST] = f->num[F_GOAL_DIST];
    return LINE_STEP;
}

/* ---- output ----------------------------------------------------------------------------- */

/* The shortest %.Ng (N = 15..17) that reads back exactly; ".0" marks integral values as
 * floating point (and keeps -0.0 distinct from 0 for any reader). */
static void format_number(char *out, size_t cap, double x) {
    if (x != x) {
        snprintf(out, cap, "\"NaN\"");
        return;
    }
    if (isinf(x)) {
        snprintf(out, cap, x > 0 ? "\"inf\"" : "\"-inf\"");
        return;
    }
    for (int digits = 15; digits <= 17; digits++) {
        snprintf(out, cap, "%.*g", digits, x);
        if (strtod(out, NULL) == x) break;
    }
    if (!strpbrk(out, ".e")) strncat(out, ".0", cap - strlen(out) - 1);
}

int main(int argc, char **argv) {
    if (argc > 0 && argv[0] && argv[0][0]) {
        const char *slash = strrchr(argv[0], '/');
        prog = slash ? slash + 1 : argv[0];
    }
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            help();
            return 0;
        }
        if (!strcmp(argv[i], "--version") || !strcmp(argv[i], "-V")) {
            printf("%s (gpc %s)%s%s\n", prog, GPC__VERSION, GPC__SOURCE[0] ? " from " : "",
                   GPC__SOURCE);
            return 0;
        }
        fprintf(stderr, "%s: unknown argument `%s` (try --help)\n", prog, argv[i]);
        return 2;
    }
    static double inputs[GPC_INPUT_LEN];
    static Fields fields;
    void *state = calloc(1, GPC_STATE_SIZE ? GPC_STATE_SIZE : 1);
    if (!state) {
        fprintf(stderr, "%s: out of memory\n", prog);
        return 2;
    }
    gpc_controller_init_inputs(inputs);
    gpc_controller_reset(state);
    static char outbuf[1 << 16];
    setvbuf(stdout, outbuf, _IOFBF, sizeof outbuf);

    Reader reader = {0};
    unsigned long long lineno = 0, bad = 0;
    int status = 0;
    for (;;) {
        char *line;
        size_t len;
        int too_long;
        int r = next_line(&reader, &line, &len, &too_long);
        if (r == 0) break;
        if (r == -2) break; /* reported below */
        if (r < 0) {
            fprintf(stderr, "%s: reading stdin: %s\n", prog,
                    errno ? strerror(errno) : "out of memory");
            status = 2;
            break;
        }
        lineno++;
        Parser ps = {line, line, line + len, {0}};
        if (too_long) {
            snprintf(ps.err, sizeof ps.err, "longer than %zu bytes", MAX_LINE);
        } else {
            ws(&ps);
            if (ps.p == ps.end) {
                gpc_controller_reset(state);
                continue;
            }
        }
        double dt = GPC_DEFAULT_DT;
        int got = too_long ? -1 : parse_line(&ps, &fields);
        if (got == 0) got = inputs_from(&ps, &fields, inputs, &dt);
        if (got < 0) {
            bad++;
            fprintf(stderr, "%s: line %llu: %s\n", prog, lineno, ps.err);
            fputs("null\n", stdout);
            continue;
        }
        if (got == LINE_DESCRIBE) {
            puts(gpc_controller_describe());
            continue;
        }
        if (fields.reset) gpc_controller_reset(state);
        if (got == LINE_RESET) continue;
        double out[2];
        gpc_controller_step_dt(inputs, state, dt, out);
        char a[40], b[40];
        format_number(a, sizeof a, out[0]);
        format_number(b, sizeof b, out[1]);
        printf("[%s, %s]\n", a, b);
    }
    if (fflush(stdout) != 0 || ferror(stdout)) {
        fprintf(stderr, "%s: writing stdout: %s\n", prog, strerror(errno));
        status = 2;
    }
    if (bad && status == 0) {
        fprintf(stderr, "%s: %llu bad line%s of %llu\n", prog, bad, bad == 1 ? "" : "s",
                lineno);
        status = 1;
    }
    free(state);
    free(reader.buf);
    free(fields.ranges.v);
    return status;
}
