/* modelDescription.xml and input files for the test hosts: just enough of them. */
#ifndef TEST_HOST_MD_H
#define TEST_HOST_MD_H
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    char name[256];
    unsigned vr;
    char causality[32];
    char type[16];
} Var;

static Var vars[4096];
static int nvars;
static char guid[256], model_id[256];

static char *slurp(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *b = malloc((size_t)n + 1);
    if (b && fread(b, 1, (size_t)n, f) != (size_t)n) { free(b); b = NULL; }
    if (b) b[n] = 0;
    fclose(f);
    return b;
}

/* attribute `key` of the tag starting at tag (up to its '>') */
static int attr(const char *tag, const char *key, char *out, size_t cap)
{
    const char *end = strchr(tag, '>');
    char pat[64];
    snprintf(pat, sizeof pat, " %s=\"", key);
    const char *p = strstr(tag, pat);
    if (!p || (end && p > end)) return 0;
    p += strlen(pat);
    const char *q = strchr(p, '"');
    if (!q) return 0;
    size_t n = (size_t)(q - p) < cap - 1 ? (size_t)(q - p) : cap - 1;
    memcpy(out, p, n);
    out[n] = 0;
    return 1;
}

static int parse_model_description(const char *path)
{
    char *xml = slurp(path);
    if (!xml) return -1;
    const char *root = strstr(xml, "<fmiModelDescription");
    const char *cs = strstr(xml, "<CoSimulation");
    if (!root || !cs || !attr(root, "guid", guid, sizeof guid) || !attr(cs, "modelIdentifier", model_id, sizeof model_id)) {
        free(xml);
        return -1;
    }
    for (const char *p = strstr(xml, "<ScalarVariable"); p && nvars < 4096; p = strstr(p + 1, "<ScalarVariable")) {
        Var *v = &vars[nvars];
        char vr[32] = "";
        if (!attr(p, "name", v->name, sizeof v->name) || !attr(p, "valueReference", vr, sizeof vr)) continue;
        v->vr = (unsigned)strtoul(vr, NULL, 10);
        if (!attr(p, "causality", v->causality, sizeof v->causality)) strcpy(v->causality, "local");
        const char *types[] = {"Real", "Integer", "Boolean", "String", "Enumeration"};
        const char *best = NULL;
        for (int i = 0; i < 5; i++) {
            char pat[32];
            snprintf(pat, sizeof pat, "<%s", types[i]);
            const char *t = strstr(p, pat);
            if (t && (!best || t < best)) { best = t; strcpy(v->type, types[i]); }
        }
        nvars++;
    }
    free(xml);
    return 0;
}

static Var *find_var(const char *name)
{
    for (int i = 0; i < nvars; i++)
        if (strcmp(vars[i].name, name) == 0) return &vars[i];
    return NULL;
}

/* ---- inputs ---- */

static int ninputs, nrows;
static unsigned input_vr[64];
static double *rows;

static int read_inputs(const char *path)
{
    FILE *f = fopen(path, "r");
    if (!f) return -1;
    char line[65536];
    if (!fgets(line, sizeof line, f)) { fclose(f); return -1; }
    for (char *tok = strtok(line, ",\r\n"); tok; tok = strtok(NULL, ",\r\n")) {
        Var *v = find_var(tok);
        if (!v || strcmp(v->type, "Real") != 0 || ninputs >= 64) {
            fprintf(stderr, "unknown Real input %s\n", tok);
            fclose(f);
            return -1;
        }
        input_vr[ninputs++] = v->vr;
    }
    size_t cap = 1024;
    rows = malloc(cap * ninputs * sizeof(double));
    while (fgets(line, sizeof line, f)) {
        if ((size_t)nrows >= cap) { cap *= 2; rows = realloc(rows, cap * ninputs * sizeof(double)); }
        char *s = line;
        for (int j = 0; j < ninputs; j++) {
            rows[nrows * ninputs + j] = strtod(s, &s);
            if (*s == ',') s++;
        }
        nrows++;
    }
    fclose(f);
    return 0;
}

#endif
