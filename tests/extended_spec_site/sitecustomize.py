"""Started by tests/spec_extension.extended_environment(): every Python process of that test builds
the extended spec. Interpreters without the project's packages (make's system python3) skip it."""

import os

if os.environ.get("ARMGEN_TEST_SPEC_EXTENSION"):
    try:
        import spec_extension
    except ImportError:
        pass
    else:
        spec_extension.install()
