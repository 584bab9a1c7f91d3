/* A stand-in for Windows' bcryptprimitives.dll, for the Wine smoke test only (never shipped).
 *
 * Rust's standard library for Windows (1.78 and later) takes its random bytes from
 * ProcessPrng in bcryptprimitives.dll, which every Windows since 10 has; Wine gained that DLL
 * only in version 9, and Debian 12 ships Wine 8, where a Rust program fails to start
 * (status c0000135, "bcryptprimitives.dll not found"). This DLL exports ProcessPrng on top of
 * RtlGenRandom (advapi32's SystemFunction036), which Wine 8 has. .ci/windows builds it with
 * MinGW-w64 and puts it in the Wine prefix's system32. */
#include <windows.h>

BOOLEAN WINAPI SystemFunction036(PVOID buffer, ULONG length);

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T length)
{
    while (length > 0) {
        ULONG chunk = length > 0x10000000 ? 0x10000000 : (ULONG)length;
        if (!SystemFunction036(data, chunk))
            return FALSE;
        data += chunk;
        length -= chunk;
    }
    return TRUE;
}
