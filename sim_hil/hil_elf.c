/* hil_elf.c - the image's symbol table: names for the protocol, function ranges for the
 * profiler.
 *
 * avr-libc's float routines share code (__subsf3 falls into __addsf3, several entry points sit
 * inside __fp_* helpers), so their sized symbols overlap and counting by "address inside
 * [value, value + size)" attributes a cycle to several functions or to none. The profiler
 * instead partitions flash: every code symbol starts a range that ends where the next one
 * starts, so each address belongs to exactly one name. */
#include <fcntl.h>
#include <gelf.h>
#include <libelf.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "hil.h"

static hil_sym_t *syms;
static size_t nsyms;

typedef struct {
    uint32_t start;
    const hil_sym_t *sym;
} range_t;
static range_t *ranges;
static size_t nranges;

static int range_cmp(const void *a, const void *b)
{
    const range_t *x = a, *y = b;
    return (x->start > y->start) - (x->start < y->start);
}

/* Among symbols at one address: a function over a label, a public name over a local one. */
static int name_rank(const hil_sym_t *s)
{
    return (s->func ? 2 : 0) + (s->name[0] != '.' && strncmp(s->name, "__", 2) != 0 ? 1 : 0);
}

static void build_ranges(void)
{
    ranges = calloc(nsyms ? nsyms : 1, sizeof *ranges);
    size_t n = 0;
    for (size_t i = 0; i < nsyms; i++) {
        if (syms[i].value < HIL_SRAM_BASE) {
            ranges[n].start = syms[i].value;
            ranges[n].sym = &syms[i];
            n++;
        }
    }
    qsort(ranges, n, sizeof *ranges, range_cmp);
    size_t k = 0; /* one name per address */
    for (size_t i = 0; i < n; i++) {
        if (k && ranges[k - 1].start == ranges[i].start) {
            if (name_rank(ranges[i].sym) > name_rank(ranges[k - 1].sym))
                ranges[k - 1].sym = ranges[i].sym;
            continue;
        }
        ranges[k++] = ranges[i];
    }
    nranges = k;
}

int hil_elf_load(const char *path)
{
    if (elf_version(EV_CURRENT) == EV_NONE)
        return -1;
    int fd = open(path, O_RDONLY);
    if (fd < 0)
        return -1;
    Elf *e = elf_begin(fd, ELF_C_READ, NULL);
    Elf_Scn *scn = NULL;
    while (e && (scn = elf_nextscn(e, scn)) != NULL) {
        GElf_Shdr sh;
        if (!gelf_getshdr(scn, &sh) || sh.sh_type != SHT_SYMTAB)
            continue;
        Elf_Data *d = elf_getdata(scn, NULL);
        size_t n = sh.sh_entsize ? sh.sh_size / sh.sh_entsize : 0;
        syms = calloc(n ? n : 1, sizeof(*syms));
        for (size_t i = 0; d && i < n; i++) {
            GElf_Sym s;
            if (!gelf_getsym(d, (int)i, &s))
                continue;
            int type = GELF_ST_TYPE(s.st_info);
            if (type == STT_SECTION || type == STT_FILE || s.st_shndx == SHN_UNDEF ||
                s.st_shndx == SHN_ABS)
                continue;
            const char *nm = elf_strptr(e, sh.sh_link, s.st_name);
            if (!nm || !*nm)
                continue;
            syms[nsyms].name = strdup(nm);
            syms[nsyms].value = (uint32_t)s.st_value;
            syms[nsyms].size = (uint32_t)s.st_size;
            syms[nsyms].func = type == STT_FUNC;
            nsyms++;
        }
    }
    if (e)
        elf_end(e);
    close(fd);
    build_ranges();
    return 0;
}

const hil_sym_t *hil_sym_find(const char *name)
{
    for (size_t i = 0; i < nsyms; i++)
        if (strcmp(syms[i].name, name) == 0)
            return &syms[i];
    return NULL;
}

long hil_sym_addr(const char *name)
{
    const hil_sym_t *s = hil_sym_find(name);
    if (!s || s->value < HIL_SRAM_BASE)
        return -1;
    return (long)(s->value - HIL_SRAM_BASE);
}

long hil_resolve_addr(const char *s)
{
    char buf[128];
    snprintf(buf, sizeof buf, "%s", s);
    long off = 0;
    char *plus = strchr(buf, '+');
    if (plus) {
        *plus = 0;
        off = strtol(plus + 1, NULL, 0);
    }
    char *end;
    long a = strtol(buf, &end, 0);
    if (*end) {
        const hil_sym_t *sy = hil_sym_find(buf);
        if (!sy)
            return -1;
        a = (long)(sy->value >= HIL_SRAM_BASE ? sy->value - HIL_SRAM_BASE : sy->value);
    }
    a += off;
    return (a >= 0 && a <= (long)HIL_RAMEND) ? a : -1;
}

size_t hil_range_count(void)
{
    return nranges;
}

size_t hil_range_of(uint32_t byte_addr)
{
    if (nranges == 0 || byte_addr < ranges[0].start)
        return nranges;
    size_t lo = 0, hi = nranges; /* last range with start <= addr */
    while (hi - lo > 1) {
        size_t mid = (lo + hi) / 2;
        if (ranges[mid].start <= byte_addr)
            lo = mid;
        else
            hi = mid;
    }
    return lo;
}

const char *hil_range_name(size_t i)
{
    return i < nranges ? ranges[i].sym->name : "?";
}
