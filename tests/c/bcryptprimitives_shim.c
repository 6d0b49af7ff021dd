/* Test-only stand-in for Windows' bcryptprimitives.dll, for Wine 8.0, which lacks it.
 *
 * Rust's standard library (1.78 and later) draws the random seed of its HashMap hasher from
 * ProcessPrng, exported by bcryptprimitives.dll: every Windows 10 has that DLL, so the FMU
 * DLLs import it, and under Wine 8.0 their LoadLibrary fails with error 126 (module not
 * found). This DLL, put next to the test program so that the loader finds it first, exports
 * ProcessPrng over BCryptGenRandom (bcrypt.dll, which Wine has). It is never shipped in an
 * FMU: on Windows the system's own DLL is loaded.
 *
 *   x86_64-w64-mingw32-gcc -shared -o bcryptprimitives.dll bcryptprimitives_shim.c -lbcrypt
 */
#include <windows.h>
#include <bcrypt.h>

/* BOOL ProcessPrng(PBYTE pbData, SIZE_T cbData): fills the buffer, always returns TRUE. */
__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T size) {
    while (size > 0) {
        ULONG chunk = size > 0x40000000 ? 0x40000000 : (ULONG)size;
        if (!BCRYPT_SUCCESS(BCryptGenRandom(NULL, data, chunk, BCRYPT_USE_SYSTEM_PREFERRED_RNG)))
            return FALSE;
        data += chunk;
        size -= chunk;
    }
    return TRUE;
}
