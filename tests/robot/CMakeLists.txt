# MuJoCo 2.2.2 (Debian's libmujoco-dev) is the reference FK / Jacobians are compared against;
# it is linked here only, never into sh::robot.
find_package(mujoco REQUIRED)
sh_test(NAME robot DIR ${CMAKE_CURRENT_SOURCE_DIR} DEPS sh::robot sh::core mujoco::mujoco)
