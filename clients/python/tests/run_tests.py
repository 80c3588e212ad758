"""Runs the client's unittest suite with RoutesTest last, so that it can check that
every route of the daemon's OpenAPI document was called by the other tests.
    VERBD_BINARY=build/server/verbd python3 clients/python/tests/run_tests.py [-v]
"""

import os
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
os.environ["VERBD_CLIENT_ALL_TESTS"] = "1"

import test_client  # noqa: E402
import test_examples  # noqa: E402
import test_parts  # noqa: E402

loader = unittest.TestLoader()
suite = unittest.TestSuite()
for module in (test_parts, test_client, test_examples):
    for name in sorted(dir(module)):
        obj = getattr(module, name)
        if isinstance(obj, type) and issubclass(obj, unittest.TestCase) and obj.__module__ == module.__name__ \
                and name not in ("DaemonCase", "RoutesTest"):
            suite.addTests(loader.loadTestsFromTestCase(obj))
suite.addTests(loader.loadTestsFromTestCase(test_client.RoutesTest))
result = unittest.TextTestRunner(verbosity=2 if "-v" in sys.argv else 1).run(suite)
sys.exit(0 if result.wasSuccessful() else 1)
