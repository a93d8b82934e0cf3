# Prints, one "key=value" a line, what an embedding host needs to start this interpreter:
# run by fmu_binary.patch_fmu at build time (the result goes into the FMU's
# resources/python_interpreter.txt) and by the FMU binary itself when the override
# variable names another interpreter.  Standard library only; Python >= 3.8.
import os
import sys
import sysconfig


def _libpython():
    get = sysconfig.get_config_var
    names = [n for n in (get("INSTSONAME"), get("LDLIBRARY")) if n and ".so" in n]
    if not names:
        names = ["libpython%d.%d%s.so.1.0" % (sys.version_info[0], sys.version_info[1], getattr(sys, "abiflags", ""))]
    dirs = [get("LIBDIR"), os.path.join(sys.base_prefix, "lib"), get("LIBPL")]
    multiarch = get("MULTIARCH")
    if multiarch:
        dirs.append(os.path.join("/usr/lib", multiarch))
    for d in dirs:
        for n in names:
            if d and os.path.isfile(os.path.join(d, n)):
                return os.path.join(d, n)
    return ""


def _static_archives():
    """PIC static libraries a shared libpython can be linked from (Debian ships -pic.a)."""
    get = sysconfig.get_config_var
    ver = get("VERSION") or "%d.%d" % sys.version_info[:2]
    abi = getattr(sys, "abiflags", "")
    names = ["libpython%s%s-pic.a" % (ver, abi), get("LIBRARY") or "libpython%s%s.a" % (ver, abi)]
    out = []
    for d in (get("LIBPL"), get("LIBDIR")):
        for n in names:
            p = os.path.join(d or "", n)
            if d and n and n.endswith(".a") and os.path.isfile(p) and p not in out:
                out.append(p)
    return out


def main():
    out = sys.stdout
    out.write("format=1\n")
    out.write("version=%d.%d\n" % sys.version_info[:2])
    out.write("hexversion=%d\n" % sys.hexversion)
    out.write("executable=%s\n" % sys.executable)
    out.write("prefix=%s\n" % sys.prefix)
    out.write("base_prefix=%s\n" % sys.base_prefix)
    out.write("shared=%s\n" % (sysconfig.get_config_var("Py_ENABLE_SHARED") or 0))
    out.write("libpython=%s\n" % _libpython())
    for a in _static_archives():
        out.write("static=%s\n" % a)
    libs = " ".join(str(sysconfig.get_config_var(k) or "") for k in ("LIBS", "SYSLIBS", "MODLIBS", "LOCALMODLIBS"))
    out.write("link_libs=%s\n" % " ".join(libs.split()))
    for p in sys.path:
        if p and os.path.isabs(p) and os.path.isdir(p) and "\n" not in p:
            out.write("path=%s\n" % p)
    out.flush()


main()
