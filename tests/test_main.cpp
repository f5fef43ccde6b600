// SPDX-License-Identifier: MIT
#define BOOST_TEST_MODULE rodem
#include <boost/test/included/unit_test.hpp>
